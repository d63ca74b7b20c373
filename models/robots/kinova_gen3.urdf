<?xml version="1.0"?>
<!--
  Kinova Gen3, 7 DoF, bare arm (no gripper, no vision module), for mcverify.

  Source of every number: Kinova's public kortex_description package, the gen3 7dof macro
  (github.com/Kinovarobotics/ros_kortex, kortex_description/arms/gen3/7dof/urdf/gen3_macro.xacro),
  as tabulated in mcverify's robot facts (robots-and-scenes.md). Joint origins, rpy (including the macro's
  rounded 3.1416 and 1.5708), inertials about the centre of mass (inertial frame rpy = 0), position, velocity and
  effort limits are copied from that source.

  Project conventions (not from the source):
  - joint names Actuator1..Actuator7 (ARCHITECTURE.md);
  - viscous joint damping 0.01 N m s/rad on every joint: the public description gives none; this small value
    stands for the actuators' viscous friction and can be switched off (PlantOptions::joint_damping = false);
  - the end-effector frame is end_effector_link (bare arm flange, approach axis z), 0.061525 m past the bracelet.
  Geometry (meshes) is left out: mcverify uses the dynamics only.
-->
<robot name="kinova_gen3">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.000648 -0.000166 0.084487" rpy="0 0 0"/>
      <mass value="1.697"/>
      <inertia ixx="0.004622" iyy="0.004495" izz="0.002079" ixy="9e-6" ixz="6e-5" iyz="9e-6"/>
    </inertial>
  </link>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="-2.3e-5 -0.010364 -0.07336" rpy="0 0 0"/>
      <mass value="1.3773"/>
      <inertia ixx="0.00457" iyy="0.004831" izz="0.001409" ixy="1e-6" ixz="2e-6" iyz="0.000448"/>
    </inertial>
  </link>
  <link name="half_arm_1_link">
    <inertial>
      <origin xyz="-4.4e-5 -0.09958 -0.013278" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.011088" iyy="0.001072" izz="0.011255" ixy="5e-6" ixz="0" iyz="-0.000691"/>
    </inertial>
  </link>
  <link name="half_arm_2_link">
    <inertial>
      <origin xyz="-4.4e-5 -0.006641 -0.117892" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.010932" iyy="0.011127" izz="0.001043" ixy="0" ixz="-7e-6" iyz="0.000606"/>
    </inertial>
  </link>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-1.8e-5 -0.075478 -0.015006" rpy="0 0 0"/>
      <mass value="0.9302"/>
      <inertia ixx="0.008147" iyy="0.000631" izz="0.008316" ixy="-1e-6" ixz="0" iyz="-0.0005"/>
    </inertial>
  </link>
  <link name="spherical_wrist_1_link">
    <inertial>
      <origin xyz="1e-6 -0.009432 -0.063883" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001596" iyy="0.001607" izz="0.000399" ixy="0" ixz="0" iyz="0.000256"/>
    </inertial>
  </link>
  <link name="spherical_wrist_2_link">
    <inertial>
      <origin xyz="1e-6 -0.045483 -0.00965" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001641" iyy="0.00041" izz="0.001641" ixy="0" ixz="0" iyz="-0.000278"/>
    </inertial>
  </link>
  <link name="bracelet_link">
    <inertial>
      <origin xyz="-9.3e-5 0.000132 -0.022905" rpy="0 0 0"/>
      <mass value="0.364"/>
      <inertia ixx="0.000214" iyy="0.000223" izz="0.00024" ixy="0" ixz="1e-6" iyz="-2e-6"/>
    </inertial>
  </link>
  <link name="end_effector_link"/>

  <joint name="Actuator1" type="continuous">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.15643" rpy="3.1416 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <origin xyz="0 0.005375 -0.12838" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.41" upper="2.41" effort="39" velocity="1.3963"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator3" type="continuous">
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <origin xyz="0 -0.21038 -0.006375" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator4" type="revolute">
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0.006375 -0.21038" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.66" upper="2.66" effort="39" velocity="1.3963"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator5" type="continuous">
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <origin xyz="0 -0.20843 -0.006375" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator6" type="revolute">
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <origin xyz="0 0.00017505 -0.10593" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.23" upper="2.23" effort="9" velocity="1.2218"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="Actuator7" type="continuous">
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <origin xyz="0 -0.10593 -0.00017505" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
    <dynamics damping="0.01" friction="0.0"/>
  </joint>
  <joint name="EndEffector" type="fixed">
    <parent link="bracelet_link"/>
    <child link="end_effector_link"/>
    <origin xyz="0 0 -0.061525" rpy="3.14159265 0 0"/>
  </joint>
</robot>
