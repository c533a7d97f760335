# The paper's randomly moving target (section 5.1.3): the target moves 30 m in all,
# under 3 % localisation uncertainty. The paper gives no law: a seeded walk with a speed
# in [0.3, 1.0] m/s (knots every 2 s, linear between them) and a turn rate of at most
# 0.5 rad/s (held for 2 s), from (0, 0) in a direction the seed draws
# (docs/controller.md "Moving references"). The walk's seed is the scenario's.
# `owmr run host_sim/scenarios/random_target.yaml [--controller pid] [--seed N]`.
name: random-target
reference: random_target
random_target:
  length: 30.0
  speed_min: 0.3
  speed_max: 1.0
  turn_rate_max: 0.5
  segment_s: 2.0
  start: [0.0, 0.0]
  heading: 0.0
controller: bls
dt_s: 0.01
mode: lockstep
seed: 1
localisation_noise: 0.03
