# The twin's CI course: flat, no obstacles, the goal 0.45 m ahead with the 0.33 m tolerance, so one
# forward roll (0.145-0.152 m on the physics) reaches it. Chained rolls are not yet reliable on the
# physics (twin/README.md), so CI does not depend on them; short_flat.yaml needs two or more.
version: 1
name: twin CI, flat, one roll to the goal
boundary: {xmin: 0.0, xmax: 2.0, ymin: 0.0, ymax: 1.6}
obstacles: []
start: [0.3, 0.8, 0.0]
goal: {position: [0.75, 0.8], tolerance: 0.33}
