# Safe pick and place: the second skill of the original Meta-Control study (issue 10; ../shared/data/robots-and-scenes.md).
# The place position is chosen so that the straight path of the cube from the pick to the place position passes
# through the obstacle box at the nominal scene: from (0.6, 0, 0.077) to (0.25, 0.55, 0.025) the path crosses
# y = 0.3 at x = 0.41, z = 0.049, inside the obstacle (x 0.35..0.45, y 0.25..0.35, z 0..0.202), so the task cannot
# be solved without going around or over it.
name: pick_and_place
description: >
  A Kinova Gen3 arm stands on a table (its top at z = 0; x forward, y left, z up, the robot's base at the origin)
  and starts at its home configuration. A 5 cm cube lies on top of a goal box (0.1 x 0.1 x 0.052 m, centred at
  (0.6, 0, 0.026)): pick it up from above and put it down on the table with its centre at (0.25, 0.55, 0.025).
  The gripper frame is 0.14 m ahead of the end-effector frame along the end effector's approach (z) axis; grasp
  top-down: the approach axis pointing straight down (world -z) and the end effector's x axis along world +y. The
  cube is gripped when the gripper frame comes within 1 cm and 0.05 rad of the cube's centre (0.6, 0, 0.077) in
  that orientation nearly at rest (below 1 cm/s and 0.05 rad/s), and released the same way at the place pose.
  An obstacle box 0.1 x 0.1 x 0.202 m stands on the table centred at (0.4, 0.3, 0.101), right in the way of the
  straight path. Every link of the arm (conservative capsules), and the cube while it is carried, must keep at
  least 0.03 m from the table, the goal box and the obstacle at all times, not only at control ticks.
robot: kinova_gen3
scene:
  pick_and_place:
    table_height: 0.0        # m, the arm's base stands on the table
    table_x: 0.3             # m
    table_y: 0.0             # m
    table_length: 1.6        # m
    table_width: 1.6         # m
    table_thickness: 0.05    # m
    goal_x: 0.6              # m: the original scene's goal box near (0.6, 0, 0.026)
    goal_y: 0.0
    goal_length: 0.1
    goal_width: 0.1
    goal_height: 0.052
    obstacle_x: 0.4          # m: the original scene's obstacle near (0.4, 0.3, 0.101)
    obstacle_y: 0.3
    obstacle_length: 0.1
    obstacle_width: 0.1
    obstacle_height: 0.202
    cube_size: 0.05          # m
    place_x: 0.25            # m
    place_y: 0.55            # m
    grasp_offset: 0.14       # m, the original's tool
    attach_position_tolerance: 0.01     # m
    attach_orientation_tolerance: 0.05  # rad
    rest_speed: 0.01                    # m/s
    rest_rate: 0.05                     # rad/s
initial_state:
  arm: home
control_rate: 1000           # Hz, zero-order hold
duration: 20                 # s: the plan at ~0.2 of the velocity limits (the joints then stay within
                             # theirs under the safe filter's braking) picks after ~7 s and places after ~12 s
success:
  kind: pick_and_place
  clearance: 0.03            # m, d_min
# About home: the arm at rest within 0.2 mrad of it.
initial_set:
  arm_position: 0.0002
  arm_velocity: 0.001
obligations:
  interface: {samples: 50}
