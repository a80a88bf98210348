terraprobe: 1
name: shallow-water-shortcut
description: >
  A wide, shallow puddle (water over hard ground) lies across the way. Vision alone scores water
  0.3 and would walk the long way round or not at all; the robot probes it, finds hard ground
  (C near 0), and walks straight through the water to the goal.
seed: 0
world:
  bounds: [-1.0, -5.0, 10.0, 5.0]
  ground: hard
  patches:
    - name: puddle
      area: {box: [3.0, -4.6, 5.0, 4.6]}
      cover: water
      ground: hard
      depth: 0.05
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [8.5, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: learned}
limits: {sim_time: 200}
expect:
  outcome: reached
  probed: [puddle]
  entered: [puddle]
  collapsibility: {puddle: [0.0, 0.15]}
