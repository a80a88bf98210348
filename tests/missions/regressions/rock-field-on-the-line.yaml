# Regression (#14 item 5, from the rig issue's notes): rock fields of 9 to 12 cm, which the rig's
# trot falls on (2 falls in 3), read as traversable on slope and roughness alone (roughness tops
# out near 4.5 cm against critical_roughness 0.1 m). The step criterion (terrain.geometry.
# critical_step, 4.5 cm, calibrated in docs/terrain.md) reads the field as untraversable.
# With critical_step: null the robot walks straight in and falls at seeds 0 and 2.
terraprobe: 1
name: rock-field-on-the-line
description: >
  A field of 10 cm rocks across the straight line to the goal, open hard ground round it. The
  rocks are low and the field is wide, so slope and roughness read it as walkable; the step
  criterion reads it as ground the rig's trot cannot walk, and the robot goes round.
seed: 0
world:
  bounds: [-1.0, -4.0, 11.0, 4.0]
  ground: hard
  relief:
    - {area: {circle: [5.0, 0.0, 1.2]}, kind: rocks, height: 0.10}
robot: {start: [0.0, 0.0, 0.0]}
goal: {position: [10.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: hsv}
limits: {sim_time: 120}
expect:
  outcome: reached
