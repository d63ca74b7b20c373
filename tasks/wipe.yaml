# Wipe the board: the second contact skill of the original Meta-Control study (issue 11;
# ../shared/data/robots-and-scenes.md). The original's desired wrench is [0, 0, 0, 0, 0, -1] (rotation first); its
# unit force cannot meet the public wiping benchmark's 1 N contact threshold with a [0.5 F, 2 F] band (half of the
# band would erase nothing), so the task asks for F = 5 N: the whole band [2.5, 10] N erases, with room to the 30 N
# peak bound.
name: wipe
description: >
  A Kinova Gen3 arm carries an eraser whose tip sits 0.14 m ahead of the end-effector frame along the end
  effector's approach (z) axis. The arm starts top-down (the approach axis along world -z, the end effector's x
  axis along world +y) with the tip touching a horizontal board whose top face is at a height of 0.1 m; the board
  is 0.5 m (along x) by 0.8 m (along y), centred at (0.5, 0) seen from above (x forward, y left, z up, the
  robot's base at the origin). A strip of marks 2 cm wide runs on the board along world y from (0.5, -0.2) to
  (0.5, 0.2); the tip starts at (0.5, -0.2). A mark is erased when the eraser (a disc of radius 2.5 cm about the
  tip) passes over it pressing with at least 1 N. The contact is compliant (about 1e4 N/m) with friction.
  measured_ee_wrench is the wrench the board applies to the end effector. Wipe the whole strip pressing on the
  board with the desired wrench [0, 0, 0, 0, 0, -5] (rotation first: 5 N down): erase at least 95 % of the marks,
  keep the normal force within [2.5, 10] N over at least 90 % of the wiping path after first contact, never press
  harder than 30 N, and keep the joint torques within the arm's effort limits.
robot: kinova_gen3
scene:
  wipe:
    board_x: 0.5           # m
    board_y: 0.0           # m
    board_height: 0.1      # m, the top face
    board_length: 0.5      # m along x (the public benchmark's 0.5 x 0.8 m table)
    board_width: 0.8       # m along y
    board_thickness: 0.02  # m
    contact_stiffness: 10000.0  # N/m: a felt eraser on a board
    contact_damping: 100.0      # N s/m: damping ratio ~0.35 against the arm's ~2 kg along z
    friction: 0.5               # Coulomb coefficient
    slip_velocity: 0.01         # m/s, friction regularisation
    eraser_offset: 0.14    # m, the tip ahead of the end-effector frame (the original's tool)
    eraser_radius: 0.025   # m
    erase_force: 1.0       # N, the contact threshold of the public wiping benchmark
    marks_x: 0.5           # m
    marks_y_start: -0.2    # m
    marks_y_end: 0.2       # m
    marks_width: 0.02      # m
    cell_size: 0.01        # m: 80 cells
    start_gap: 0.0         # m, the tip touches the board at the start
initial_state:
  arm: start               # the inverse-kinematics pose with the tip on the strip's start (Plant::start_arm_configuration)
control_rate: 1000         # Hz, zero-order hold
duration: 6                # s
success:
  kind: wipe
  contact_sensor: Contact
  desired_force: 5             # N, F of the desired wrench [0, 0, 0, 0, 0, -F]
  min_erased_fraction: 0.95
  band_low: 0.5                # the band [0.5 F, 2 F]
  band_high: 2.0
  min_band_fraction: 0.9       # of the wiping path after first contact
  max_force: 30                # N, peak normal force
# The set sampled claims draw from: the arm about its start (0.2 mrad moves the tip ~0.2 mm: up to ~2 N of
# contact force), at rest within 1 mrad/s.
initial_set:
  arm_position: 0.0002
  arm_velocity: 0.001
obligations:
  interface: {samples: 50}
  task_success: {samples: 20, confidence: 0.99}
  actuator_limits: {samples: 20, confidence: 0.99}
admissible_strategies:
  - task_model: [placeholder, none]
    task_controller: CartesianInterpolationController
    tracking_controller: PoseForceController
    why: >-
      the force along the board's normal is what matters and the board's height is uncertain: a Cartesian path
      across the strip for the pose axes, and the desired wrench on the normal axis (hybrid pose/force control),
      so that the force does not depend on where exactly the board is
