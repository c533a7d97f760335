# The paper's point-to-point task (section 5.1.1): (0, 0, 0) -> (12 m, 11 m, 2*pi/3)
# under 3 % localisation uncertainty. `make demo` runs it with BLS and with PID.
name: point-to-point
start: [0.0, 0.0, 0.0]
goal: [12.0, 11.0, 2.0943951]
controller: bls
duration_s: 20
dt_s: 0.01
mode: lockstep
seed: 1
localisation_noise: 0.03
