terraprobe: 1
name: hidden-pit
description: >
  Leaves (plants cover) hide a covered hole. The camera sees only plants (semi-traversable 0.8);
  the probe finds nothing to push on (C = 1), the robot marks the patch untraversable, walks
  around it and reaches the goal without falling.
seed: 0
world:
  bounds: [-1.0, -4.0, 10.0, 4.0]
  ground: hard
  patches:
    - name: leaves-over-hole
      area: {box: [3.5, -2.2, 5.0, 2.2]}
      cover: plants
      ground: pit
      depth: 0.8
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [8.5, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: learned}
limits: {sim_time: 200}
expect:
  outcome: reached
  probed: [leaves-over-hole]
  avoided: [leaves-over-hole]
  collapsibility: {leaves-over-hole: [0.95, 1.0]}
