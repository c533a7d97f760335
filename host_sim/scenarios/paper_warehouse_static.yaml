# The paper's stationary warehouse run (section 5.2.1, Fig. 11, Tables 2-3) on
# the warehouse after the paper's geometry: from the loading area's corner to
# the aisle along the right wall; the A* optimum on the map is 864.08 px
# (the paper's 863.01 px). Nothing appears. Compare the methods with
#   owmr-hybrid host_sim/scenarios/paper_warehouse_static.yaml --method hybrid|fahp|astar
map: ../maps/paper_warehouse.yaml
start: [6.0, 6.0, 0.0]
goal: [73.5, 45.0, 0.0]
robot_radius: 0.3
sensor:
  range: 1.5
  resolution_deg: 5
  lidar_rays: 720
fahp: {a: 2, b: 3, c: 2, d: 1, method: chang}
planner:
  method: hybrid
  scale: 15
  search: jps
  safety_margin: 0.05
  goal_tolerance: 0.1
speed: 1.0
time_step: 0.05
max_time: 1000
