# Default course: the paper's 4 m x 1.6 m lab workspace with four 0.4 m x 0.27 m boxes
# (robot_3bar.json published_planner_defaults). Start and goal on opposite ends; goal tolerance is
# one footprint length (0.33 m, the closed-loop success radius of the paper's hardware trials).
version: 1
name: default 4 m x 1.6 m, four boxes
boundary: {xmin: 0.0, xmax: 4.0, ymin: 0.0, ymax: 1.6}
obstacles:
  - {type: box, center: [1.0, 0.55], size: [0.4, 0.27], yaw: 0.0}
  - {type: box, center: [1.7, 1.1], size: [0.4, 0.27], yaw: 0.5}
  - {type: box, center: [2.4, 0.45], size: [0.4, 0.27], yaw: 1.5708}
  - {type: box, center: [3.1, 1.05], size: [0.4, 0.27], yaw: -0.3}
start: [0.3, 0.8, 0.0]
goal: {position: [3.7, 0.8], tolerance: 0.33}
