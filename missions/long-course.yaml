terraprobe: 1
name: long-course
description: >
  A long course through several questionable regions: plants on hard ground (probe, cross),
  a shallow puddle (probe, cross), plants over collapsible soil (probe, go around) and deep
  water (probe, go around). The robot probes each region it meets and reaches the goal.
seed: 0
world:
  bounds: [-1.0, -5.0, 25.0, 5.0]
  ground: hard
  patches:
    - name: hedge-on-hard-ground
      area: {box: [3.0, -4.6, 4.5, 4.6]}
      cover: plants
      ground: hard
    - name: shallow-puddle
      area: {box: [8.0, -4.6, 9.5, 4.6]}
      cover: water
      ground: hard
      depth: 0.05
    - name: bush-on-soft-soil
      area: {box: [13.0, -3.5, 15.0, 3.5]}
      cover: plants
      ground: collapsible
    - name: deep-pond
      area: {box: [18.5, -3.0, 20.5, 3.0]}
      cover: water
      ground: pit
      depth: 0.8
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [23.5, 0.0], tolerance: 0.3}
plugins:
  # hsv, not learned: on this 35 m course the network more than doubles the wall time (2.4x in
  # `terraprobe bench missions long-course --segmenters hsv,learned`); both meet the expect: below
  segmenter: {use: hsv}
limits: {sim_time: 400}
expect:
  outcome: reached
  probed: [hedge-on-hard-ground, shallow-puddle, bush-on-soft-soil, deep-pond]
  entered: [hedge-on-hard-ground, shallow-puddle]
  avoided: [bush-on-soft-soil, deep-pond]
