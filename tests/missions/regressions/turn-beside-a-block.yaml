# Regression (#14, found on generated scene paper-2026-s035): a 0.6 m block 0.4 m beside the way
# round a bush over collapsible soil. Stopped beside the block, the robot turned on the spot to
# back up, its rear thigh swept into the block's corner 0.48 m from the base centre, and it fell
# ("trunk or thigh contact"). The footprint disk (0.3 m) and the trunk (0.32 m half length) both
# missed it: the rear knees reach 0.46 m back. The body's box now comes from the rig, and a turn
# that would sweep it over relief is refused (the robot backs straight instead). dea1f06 falls here.
terraprobe: 1
name: turn-beside-a-block
description: >
  Plants over collapsible soil across the line to the goal, a 0.6 m block 0.4 m beside the way
  round them on the right and another on the left. The robot probes, goes round on the right and
  has to turn beside the block without its legs touching it.
seed: 497439253
world:
  bounds: [-1.0, -5.0, 12.01, 5.0]
  ground: hard
  patches:
  - name: plants-1
    area:
      box: [4.78, -2.63, 6.04, 3.28]
    cover: plants
    ground: collapsible
  relief:
  - area:
      circle: [6.43, -3.02, 0.48]
    kind: rocks
    height: 0.11
  - area:
      box: [3.5, -3.22, 3.9, -2.39]
    kind: block
    height: 0.6
  - area:
      box: [2.99, 1.44, 3.39, 3.41]
    kind: block
    height: 0.6
robot:
  model: aliengo
  start: [0.0, 0.0, 0.0]
  speed: 0.4
goal:
  position: [11.01, 0.0]
  tolerance: 0.3
plugins:
  segmenter: {use: hsv}
  path_planner: {use: dijkstra}
  probe_planner: {use: nearest}
  force_sensor:
    use: sim
    with: {noise_std: 1.5}
  rig: {use: pybullet}
tree: default
limits: {sim_time: 173.0}
expect:
  outcome: reached
  avoided: [plants-1]
