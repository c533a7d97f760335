# The paper's dynamic warehouse run (section 5.2.2, Fig. 12) on the warehouse
# after the paper's geometry: from the loading area east along the aisle
# y 12..18 m to the short aisle. Two pallets appear across aisles (3 x 6 m,
# edges on the map's 3 m lattice): the first across the initial path's aisle,
# the second across the aisle above it, which the path planned around the
# first takes; the final path goes round below. The hybrid replans twice, as
# in the paper. The LiDAR reaches 12 m, so a pallet is seen down the aisle.
#   owmr-hybrid host_sim/scenarios/paper_warehouse_dynamic.yaml
#   owmr-hybrid host_sim/scenarios/paper_warehouse_dynamic.yaml --method astar --scale 1
map: ../maps/paper_warehouse.yaml
start: [15.0, 16.5, 0.0]
goal: [43.5, 16.5, 0.0]
robot_radius: 0.3
sensor:
  range: 1.5
  resolution_deg: 5
  lidar_range: 12.0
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
obstacles:
  # A pallet across the aisle y 12..18 m (x 30..33 m), on the initial path.
  - {shape: rect, center: [31.5, 15.0], size: [3.0, 6.0], appear: 3.0}
  # A pallet across the aisle y 21..27 m (x 30..33 m), on the path planned
  # around the first one.
  - {shape: rect, center: [31.5, 24.0], size: [3.0, 6.0], appear: 6.0}
