# A short run for the closed loop on the CAN bus (owmr run: planner, firmware
# and plant in lockstep): about 6 m across the warehouse's lower-left corner,
# with a pallet that appears on the planned path after the start, so the
# planner must see it through its LiDAR and replan. Used by
# tests/loop/test_planner_loop.py.
#   owmr run host_sim/scenarios/warehouse_bus.yaml --plot
#   owmr-hybrid host_sim/scenarios/warehouse_bus.yaml
name: warehouse-bus
map: ../maps/warehouse.yaml
start: [12.0, 22.0, 0.0]
goal: [16.0, 27.0, 0.0]
robot_radius: 0.3
sensor:
  range: 1.5
  resolution_deg: 5
fahp: {a: 2, b: 3, c: 2, d: 1, method: chang}
planner:
  method: hybrid
  scale: 1
  search: jps
  safety_margin: 0.25          # the firmware rounds the corners between sub-goals
  goal_tolerance: 0.15
obstacles:
  # Appears at t = 1 s across the path, 1.5 m ahead of the robot's way.
  - {shape: circle, center: [14.2, 24.6], radius: 0.4, appear: 1.0}
# The closed-loop run
controller: bls
dt_s: 0.01
duration_s: 60
seed: 1
localisation_noise: 0
