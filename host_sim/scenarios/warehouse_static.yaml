# The paper's stationary warehouse run (section 5.2.1, Fig. 11, Table 3):
# across the 800 x 600 warehouse, nothing appears. Compare the methods with
#   owmr-hybrid host_sim/scenarios/warehouse_static.yaml --method hybrid|fahp|astar
map: ../maps/warehouse.yaml
start: [4.0, 4.0, 0.0]
goal: [76.0, 56.0, 0.0]
robot_radius: 0.3
sensor:
  range: 1.5
  resolution_deg: 5
  lidar_rays: 720
fahp: {a: 2, b: 3, c: 2, d: 1, method: chang}
planner:
  method: hybrid
  scale: 5
  search: jps
  safety_margin: 0.05
  goal_tolerance: 0.1
speed: 1.0
time_step: 0.05
max_time: 1000
