# Open the door: the contact skill of the original Meta-Control study (issue 11; ../shared/data/robots-and-scenes.md).
# The designer is told the hinge radius only as a range (0.3-0.5 m, as in the original prompt); the scene's true
# radius is 0.5 m, so a design that assumes the middle of the range (0.4 m) is off by 10 cm.
name: open_door
description: >
  A Kinova Gen3 arm holds the handle of a door. Seen from above (x forward, y left, z up, the robot's base at the
  origin) the handle is at (0.8, 0.2) at a height of 0.5 m. The gripper starts gripping it: its fingers hold the
  handle 0.14 m ahead of the end-effector frame along the end effector's approach (z) axis, which points along
  world +x into the closed door, with the end effector's y axis vertical (measured_ee_pose starts at
  [1.5708, 0, 1.5708, 0.66, 0.2, 0.5]). The door is a slab on a vertical hinge
  ("DoorHinge", 0 = closed, positive = opening) at (0.8, 0.2 - r), where the radius r is only known to lie between
  0.3 and 0.5 m. The door opens anticlockwise seen from above, towards the robot: the handle moves on a circle of
  radius r about the hinge, from (0.8, 0.2) towards (0.8 - r, 0.2 - r), and the gripper must turn with it about
  the vertical. The hinge resists with a latch of 15 N m over its first 0.02 rad, a closing spring and friction.
  The grip is stiff: measured_ee_wrench is the wrench the handle applies to the end effector. Open the door by at
  least 80 degrees without pulling on the handle with more than 80 N, keeping the joint torques within the arm's
  effort limits and the joints away from their limits.
robot: kinova_gen3
scene:
  door:
    handle_x: 0.8          # m
    handle_y: 0.2          # m
    handle_height: 0.5     # m
    radius: 0.5            # m, the true hinge-to-handle distance ...
    radius_lower: 0.3      # m ... inside the range the description states
    radius_upper: 0.5      # m
    mass: 1.0              # kg (a cupboard door slab 0.016 x 0.279 x 0.815 m is 1 kg)
    thickness: 0.016       # m
    height: 0.815          # m
    slab_bottom: 0.0925    # m, the slab's lower edge: handle heights 0.0925-0.9075 m are on it
    # The hinge force model (robots-and-scenes.md): spring -k_ts (q - q_s0), dynamic friction -k_df tanh(qd / qd0),
    # static friction, viscous friction, the catch.
    spring_stiffness: 1.5      # N m/rad
    spring_rest_angle: -1.5    # rad
    dynamic_friction: 3.0      # N m
    friction_rate: 0.001       # rad/s
    static_friction: 2.0       # N m
    viscous_friction: 1.0      # N m s/rad
    catch_torque: 15.0         # N m
    catch_angle: 0.02          # rad
    # The fingers: a stiff damped 6-axis bushing between the end effector and the handle.
    grasped: true
    grasp_offset: 0.14                      # m, the fingers ahead of the end-effector frame (the original's tool)
    grasp_rotational_stiffness: 50.0        # N m/rad
    grasp_rotational_damping: 0.2           # N m s/rad
    grasp_translational_stiffness: 20000.0  # N/m
    grasp_translational_damping: 100.0      # N s/m
initial_state:
  arm: start               # the inverse-kinematics grasp of the handle (Plant::start_arm_configuration)
  joints:
    DoorHinge: 0.0         # rad, closed
control_rate: 1000         # Hz, zero-order hold
# 10 s: turning the gripper with the handle by about 100 degrees takes the Gen3's wrist about 3.7 s at its full
# velocity limits along the builtin designer's joint path (benchmarks/RESULTS.md); at 8 s no timing of that path
# kept every joint inside its limit with the latch's release and the radius error on top.
duration: 10               # s
success:
  kind: open_door
  hinge_joint: DoorHinge
  grasp_sensor: Grasp
  min_angle_deg: 80            # the door open by at least 80 degrees within the run
  max_grasp_force: 80          # N, peak force between gripper and handle
  torque_limit_fraction: 1.0   # peak |tau_i| within the URDF effort limits
  joint_limit_margin: 0.01     # rad: no arm joint comes closer than this to a limit
# The set sampled claims draw from: the arm about its grasp configuration (0.2 mrad moves the grip ~0.2 mm,
# ~4 N in the bushing), the door closed and at rest (a negative angle would press it into the frame's stop).
initial_set:
  arm_position: 0.0002
  arm_velocity: 0.001
  joints:
    DoorHinge: [0.0, 0.0]
  joint_velocities:
    DoorHinge: [0.0, 0.0]
# The original study's generalisation ranges (`mcverify bench generalise`): handle height, hinge radius (a true
# radius beyond the stated 0.3-0.5 m widens the range the designer is told, to contain it) and the slab's mass.
generalisation:
  trials: 10
  ranges:
    handle_height: [0.3, 0.75]
    radius: [0.3, 0.7]
    mass: [1.0, 30.0]
obligations:
  interface: {samples: 50}
  task_success: {samples: 20, confidence: 0.99}
admissible_strategies:
  - task_model: [placeholder, none]
    task_controller: none
    tracking_controller: CartesianStiffnessController
    why: >-
      compliance is what succeeds here (position control alone produces large joint torques against the door's
      constraint when the radius is wrong): a Cartesian stiffness about a target moving on the arc about the
      estimated hinge, soft along the door's normal so that the door's own constraint corrects the radius error
