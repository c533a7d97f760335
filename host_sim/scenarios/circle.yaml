# The paper's circular path tracking (section 5.1.2) under 3 % localisation uncertainty.
# The paper gives no circle: one lap of radius 2 m at 0.5 m/s, counter-clockwise from
# (2, 0), the robot starting on it (docs/controller.md "Moving references").
# `owmr run host_sim/scenarios/circle.yaml [--controller pid]`.
name: circle
reference: circle
circle:
  centre: [0.0, 0.0]
  radius: 2.0
  speed: 0.5
  laps: 1
  heading: 0.0
controller: bls
dt_s: 0.01
mode: lockstep
seed: 1
localisation_noise: 0.03
