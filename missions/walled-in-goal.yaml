terraprobe: 1
name: walled-in-goal
description: >
  The goal stands on an island ringed by plants over collapsible soil. The robot probes the
  ring, finds it collapsible (C >= 0.8), marks it untraversable and, with no way left to the
  goal, stops safely: outcome no_path, no fall, no step onto the ring.
seed: 0
world:
  bounds: [-1.0, -4.0, 10.0, 4.0]
  ground: hard
  patches:
    - name: ring
      area: {box: [4.0, -4.0, 10.0, 4.0]}
      cover: plants
      ground: collapsible
    - name: island
      area: {box: [6.5, -1.0, 8.5, 1.0]}
      cover: none
      ground: hard
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [7.5, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: learned}
limits: {sim_time: 150}
expect:
  outcome: no_path
  probed: [ring]
  avoided: [ring]
  collapsibility: {ring: [0.8, 1.0]}
