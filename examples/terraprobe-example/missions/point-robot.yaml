terraprobe: 1
name: point-robot-moss
description: >
  The example's point rig (a kinematic robot on a flat map, no simulator) walks 6 m to the goal
  across a strip of moss that spans the map. The threshold segmenter sees the moss as plants,
  the default tree stops to press it with the closest-cell probe planner, reads hard ground
  (110 N, C = 0) and walks on across it.
seed: 0
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [6.0, 0.0], tolerance: 0.3}
plugins:
  rig:
    use: point
    with:
      patches:
        - {name: moss, box: [2.5, -2.0, 3.5, 2.0], rgb: [40, 160, 50], force_n: 110.0, cover: plants, ground: hard}
  segmenter: {use: threshold}
  path_planner: {use: dijkstra}
  probe_planner: {use: closest-cell}
  force_sensor: {use: sim, with: {noise_std: 0.5}}
tree: default
limits: {sim_time: 120}
