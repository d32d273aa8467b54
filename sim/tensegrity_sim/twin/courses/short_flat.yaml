# A short flat course for the twin's CI run: no obstacles, the goal about three rolls ahead.
version: 1
name: twin short flat, no obstacles
boundary: {xmin: 0.0, xmax: 2.0, ymin: 0.0, ymax: 1.6}
obstacles: []
start: [0.3, 0.8, 0.0]
goal: {position: [0.9, 0.8], tolerance: 0.33}
