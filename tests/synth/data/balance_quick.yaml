# The balance task of tasks/balance.yaml with small sample counts, for the end-to-end synthesis tests (the
# pipeline is the same; only the statistics of the sampled obligations are weaker).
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
obligations:
  riccati: {}
  model_stability: {}
  interface: {samples: 20}
  plant_stability: {}
  model_fidelity: {samples: 6, confidence: 0.9, horizon: 0.5}
  task_convergence: {samples: 6, confidence: 0.9, horizon: 3}
  task_success: {samples: 4, confidence: 0.9}
