# Balance: the cart-pole skill of the original Meta-Control study (../shared/data/robots-and-scenes.md).
name: balance
description: >
  A cart is welded to the end effector of a Kinova Gen3 arm and carries a pole of 0.25 m on an unactuated pin
  ("PolePin") whose axis is the world x axis; PolePin = 0 is the pole pointing straight up, and a positive angle
  tilts the pole tip towards -y. The pole starts tilted by 0.1 rad. Balance the pole upright by pushing the cart
  along the world y axis, while holding the end effector near its home pose: its x and z position and its
  orientation must stay where they started, and the cart must come back to where it started.
robot: kinova_gen3
scene:
  cart_pole:
    cart_mass: 0.1      # kg
    pole_mass: 0.01     # kg, point mass at the tip
    pole_length: 0.25   # m
initial_state:
  arm: home
  joints:
    PolePin: 0.1        # rad
control_rate: 1000      # Hz, zero-order hold
duration: 10            # s
success:
  kind: balance
  pole_joint: PolePin
  angle_tolerance: 0.02           # rad: |angle| below this ...
  settle_time: 3.0                # s: ... from at most 3 s on, to the end
  ee_xz_tolerance: 0.01           # m, end-effector x and z from the start
  ee_orientation_tolerance: 0.02  # rad, end-effector orientation from the start
  ee_y_max_deviation: 0.08        # m, the cart's travel along y
  ee_y_final_tolerance: 0.01      # m, y back near the start at the end
generalisation:
  trials: 10
  ranges:
    pole_mass: [0.01, 0.5]            # kg
    cart_mass: [0.05, 0.5]            # kg
    initial_pole_angle: [-0.5, 0.5]   # rad
# The set sampled claims draw from: every coordinate of the plant state, uniform in a box about the initial state.
initial_set:
  arm_position: 0.0002            # rad, every arm joint about its initial angle
  arm_velocity: 0.001             # rad/s, every arm joint
  joints:
    PolePin: [-0.1, 0.1]          # rad
  joint_velocities:
    PolePin: [-0.05, 0.05]        # rad/s
# Minimum sample counts and confidence of the certificate's sampled claims (the checker enforces them).
obligations:
  riccati: {}
  model_stability: {}
  interface: {samples: 50}
  plant_stability: {}
  # The task model ignores the tracking controller's transient from a perturbed arm state: over the full-state
  # set the builtin design's normalized error reaches ~0.2 on small task states (a sign error gives > 1).
  model_fidelity: {samples: 30, confidence: 0.99, horizon: 1.0, tolerance: 0.3}
  task_convergence: {samples: 30, confidence: 0.99, horizon: 3}
  task_success: {samples: 20, confidence: 0.99}
# The strategies an expert accepts: the benchmark harness's design stage (mcverify bench ablation).
admissible_strategies:
  - task_model: linear
    task_controller: LQRController
    tracking_controller: PoseForceController
    why: >-
      a linear cart-pole model about the upright pole with a stabilizing LQR on it, and a tracking controller
      that applies the LQR's cart force along y while holding the rest of the end-effector pose
  - task_model: placeholder
    task_controller: none
    tracking_controller: PoseForceController
    why: >-
      template mode (no task level): the balancing law lives in the tracking converter, and what the strategy must
      get right is a force-capable tracking controller along y
