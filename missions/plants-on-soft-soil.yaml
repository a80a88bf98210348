# The paper's simulation scenario (Haddeler et al. 2022, section 6.1, figures 5 and 6).
terraprobe: 1
name: plants-on-soft-soil
description: >
  Paper 6.1. Plants hide collapsible soil across the straight line to the goal, and deep water
  lies beyond them. The robot sees the plants (semi-traversable 0.8), stops within reach, probes,
  finds C >= 0.8, marks the bush untraversable and walks around it; it then sees the water
  (semi-untraversable 0.3), probes it, finds no bottom (C = 1), avoids it and reaches the goal.
  Without probing (tree vision-only) it walks into the bush and falls.
seed: 0
world:
  bounds: [-1.0, -5.0, 15.0, 5.0]
  ground: hard
  patches:
    - name: bush
      area: {box: [4.0, -3.5, 6.0, 3.5]}
      cover: plants
      ground: collapsible
    - name: deep-water
      area: {box: [9.0, -3.0, 11.0, 3.0]}
      cover: water
      ground: pit
      depth: 0.6
  relief:
    - {area: {circle: [7.5, -4.2, 0.6]}, kind: rocks, height: 0.12}
    - {area: {box: [12.4, -5.0, 12.8, -3.4]}, kind: block, height: 0.6}
robot:
  model: aliengo
  start: [0.0, 0.0, 0.0]
  speed: 0.4
goal: {position: [14.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: learned}
  path_planner: {use: dijkstra}
  probe_planner: {use: nearest}
  force_sensor: {use: sim, with: {noise_std: 1.5}}
terrain:
  resolution: 0.05
  semantic_traversability: {plants: 0.8, water: 0.3}
probing:
  f_hard: 100.0
  questionable: [plants, water]
  reach: [0.4, 0.7]
tree: default
limits: {sim_time: 300}
expect:
  outcome: reached
  probed: [bush, deep-water]
  avoided: [bush, deep-water]
  collapsibility: {bush: [0.8, 1.0], deep-water: [0.95, 1.0]}
