# The paper's dynamic warehouse run (section 5.2.2, Fig. 12): the same
# warehouse, another start and goal, and obstacles that appear on the way.
# The first blocks the aisle the initial path runs through, the second the
# aisle of the path planned around the first, so the robot must replan at
# least twice; a third (a slow trolley) crosses the main aisle. The planner
# sees them only through its LiDAR.
#   owmr-hybrid host_sim/scenarios/warehouse_dynamic.yaml
#   owmr-hybrid host_sim/scenarios/warehouse_dynamic.yaml --method astar --scale 1
map: ../maps/warehouse.yaml
start: [12.0, 22.0, 0.0]
goal: [72.0, 43.0, 0.0]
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
obstacles:
  # A pallet dropped across the aisle y = 34.2..37.0 m, on the initial path.
  - {shape: rect, center: [40.0, 35.6], size: [1.0, 2.8], appear: 10.0}
  # A second pallet across the aisle y = 42.2..45.0 m, on the path planned
  # around the first one.
  - {shape: rect, center: [60.0, 43.6], size: [1.0, 2.8], appear: 20.0}
  # A trolley moving west along the main cross aisle, gone after a minute.
  - {shape: circle, center: [75.0, 30.5], radius: 0.4, velocity: [-0.5, 0.0], appear: 0.0, vanish: 60.0}
