# Regression (#14, found on generated scene paper-7717-s016): two plant patches 0.2 m apart form
# one region (the cluster tolerance joins cells up to 4 apart). The first lies on hard ground,
# the second over collapsible soil. A press on the first must not clear the second.
terraprobe: 1
name: joined-patches
description: >
  A plant patch on hard ground and, 0.2 m beyond it, one over collapsible soil: one region on
  the map. The robot presses the first (C near 0) and walks onto it, presses the second before
  stepping on it (C >= 0.8), goes round it (1 m of hard ground on either side) and reaches the
  goal.
seed: 0
world:
  bounds: [-1.0, -3.6, 10.0, 3.6]
  ground: hard
  patches:
    - name: plants-on-hard-ground
      area: {circle: [2.6, 0.0, 1.2]}
      cover: plants
      ground: hard
    - name: plants-on-collapsible-soil
      area: {box: [4.0, -2.4, 5.5, 2.4]}
      cover: plants
      ground: collapsible
robot: {model: aliengo, start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [9.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: oracle}
  force_sensor: {use: sim, with: {noise_std: 1.5}}
tree: default
limits: {sim_time: 200}
expect:
  outcome: reached
  probed: [plants-on-hard-ground, plants-on-collapsible-soil]
  avoided: [plants-on-collapsible-soil]
  collapsibility: {plants-on-hard-ground: [0.0, 0.15], plants-on-collapsible-soil: [0.8, 1.0]}
