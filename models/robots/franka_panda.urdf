<?xml version="1.0"?>
<!--
  Franka Emika Panda, 7 DoF, with the Franka Hand's inertia (fingers not modelled), for mcverify.

  Sources: joint origins and axes from franka_description's arm xacro (github.com/frankaemika/franka_ros,
  franka_description/robots/panda_arm.xacro, panda_arm.urdf.xacro) and its joint limits (joint_limits.yaml);
  inertials (about the centre of mass, inertial frame rpy = 0) from the newer "fer" inertials of
  franka_description (github.com/frankaemika/franka_description, robots/fer/inertials.yaml); hand inertial from
  the same package's hand description. All as tabulated in mcverify's robot facts (robots-and-scenes.md).

  Project conventions (not from the source):
  - joint names Actuator1..Actuator7 (ARCHITECTURE.md), link names panda_link0..panda_link8 as in the source;
  - the end-effector frame is the flange, panda_link8 (0.107 m along link 7's z axis);
  - panda_hand is fixed to the flange with the source's -pi/4 rotation about z; its mass is merged into link 7
    by the loader and it does not move the end-effector frame;
  - viscous joint damping 0.01 N m s/rad on every joint: the public description gives none for the real arm; this
    small value stands for viscous friction and can be switched off (PlantOptions::joint_damping = false).
  Geometry (meshes) is left out: mcverify uses the dynamics only.
-->
<robot name="franka_panda">
  <link name="panda_link0"/>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.00033 -0.02204 -0.04762" rpy="0 0 0"/>
      <mass value="2.7907"/>
      <inertia ixx="0.015648" iyy="0.014399" izz="0.005004" ixy="5.3e-6" ixz="-3.7e-5" iyz="-0.002485"/>
    </inertial>
  </link>
  <link name="panda_link2">
    <inertial>
      <origin xyz="0.00038 -0.09211 0.01908" rpy="0 0 0"/>
      <mass value="2.5420"/>
      <inertia ixx="0.016624" iyy="0.004625" izz="0.015451" ixy="3.1e-5" ixz="8.4e-6" iyz="0.003559"/>
    </inertial>
  </link>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.05152 0.01696 -0.02971" rpy="0 0 0"/>
      <mass value="2.2513"/>
      <inertia ixx="0.006317" iyy="0.008663" izz="0.006578" ixy="9.73e-4" ixz="0.002925" iyz="9.35e-4"/>
    </inertial>
  </link>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05113 0.05825 0.01698" rpy="0 0 0"/>
      <mass value="2.2037"/>
      <inertia ixx="0.007846" iyy="0.006495" izz="0.010031" ixy="-0.003396" ixz="0.001587" iyz="-0.001815"/>
    </inertial>
  </link>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-5e-5 0.0373 -0.0928" rpy="0 0 0"/>
      <mass value="2.2855"/>
      <inertia ixx="0.02297" iyy="0.020951" izz="0.004306" ixy="-9.5e-6" ixz="-2.1e-5" iyz="0.003823"/>
    </inertial>
  </link>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.06572 -0.00371 0.00153" rpy="0 0 0"/>
      <mass value="1.353"/>
      <inertia ixx="8.80e-4" iyy="0.002778" izz="0.002867" ixy="-2.15e-4" ixz="-1.19e-4" iyz="1.3e-5"/>
    </inertial>
  </link>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.00089 -0.00044 0.05491" rpy="0 0 0"/>
      <mass value="0.35973"/>
      <inertia ixx="1.95e-4" iyy="1.92e-4" izz="1.79e-4" ixy="1.7e-6" ixz="1.5e-6" iyz="-1.3e-6"/>
    </inertial>
  </link>
  <link name="panda_link8"/>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" iyy="0.0025" izz="0.0017" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="Actuator1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Flange" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <joint name="HandMount" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
</robot>
