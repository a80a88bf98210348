# The paper's real-world scenario (Haddeler et al. 2022, section 6.2, figure 7).
terraprobe: 1
name: real-world-plants
description: >
  Paper 6.2. A first plant patch lies on hard ground: the robot probes it (C near 0), finds it
  traversable and walks over it. A second plant patch hides collapsible soil: the robot probes
  it (C >= 0.8), marks it untraversable, walks around it and reaches the goal.
seed: 0
world:
  bounds: [-1.0, -4.0, 11.0, 4.0]
  ground: hard
  patches:
    - name: plants-on-hard-ground
      area: {box: [2.5, -2.5, 3.5, 2.5]}
      cover: plants
      ground: hard
    - name: plants-on-soft-soil
      area: {box: [6.0, -2.5, 7.5, 2.5]}
      cover: plants
      ground: collapsible
robot: {model: aliengo, start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [10.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: learned}
  force_sensor: {use: sim, with: {noise_std: 1.5}}
tree: default
limits: {sim_time: 240}
expect:
  outcome: reached
  probed: [plants-on-hard-ground, plants-on-soft-soil]
  entered: [plants-on-hard-ground]
  avoided: [plants-on-soft-soil]
  collapsibility: {plants-on-hard-ground: [0.0, 0.15], plants-on-soft-soil: [0.8, 1.0]}
