# The balance task of tasks/balance.yaml with small sample counts and a 5 s run, for the benchmark harness's
# end-to-end tests (the pipeline is the same; only the statistics of the sampled obligations are weaker).
name: balance_quick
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
duration: 5             # s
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
obligations:
  riccati: {}
  model_stability: {}
  interface: {samples: 20}
  plant_stability: {}
  # tolerance as in tasks/balance.yaml (the task model ignores the tracking transient: ~0.2 on correct designs)
  model_fidelity: {samples: 6, confidence: 0.9, horizon: 0.5, tolerance: 0.3}
  task_convergence: {samples: 6, confidence: 0.9, horizon: 3}
  task_success: {samples: 4, confidence: 0.9}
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
