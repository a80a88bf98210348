terraprobe: 1
name: slope-and-rocks
description: >
  No questionable ground, only geometry: a 10-degree ramp up to a plateau and down again, then a
  field of rocks too rough to cross beside a tall block. The robot never probes; it walks over the
  ramps, plans around the rocks and the block on slope and roughness alone, and reaches the goal.
seed: 0
world:
  bounds: [-1.0, -4.0, 14.0, 4.0]
  ground: hard
  relief:
    - {area: {box: [2.0, -4.0, 4.0, 4.0]}, kind: ramp, rise: 0.35, axis: x}
    - {area: {box: [4.0, -4.0, 6.0, 4.0]}, kind: block, height: 0.35}
    - {area: {box: [6.0, -4.0, 8.0, 4.0]}, kind: ramp, rise: 0.35, axis: -x}
    - {area: {circle: [10.5, 0.0, 1.0]}, kind: rocks, height: 0.25}
    - {area: {box: [10.3, 1.0, 10.7, 4.0]}, kind: block, height: 0.9}
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [13.0, 0.0], tolerance: 0.3}
plugins:
  # hsv, not learned: nothing here is plants or water, the course is judged on geometry alone
  segmenter: {use: hsv}
limits: {sim_time: 200}
expect:
  outcome: reached
