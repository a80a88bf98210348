terraprobe: 1
name: huge-world
description: >
  A 1 km x 1 km world (the largest the schema accepts) with a short walk: 3 m over hard ground
  past a small bush. Its map must start small around the robot and grow with what the camera
  sees, not be sized from the bounds (20000 x 20000 cells at 0.05 m).
seed: 0
world:
  bounds: [-500.0, -500.0, 500.0, 500.0]
  ground: hard
  patches:
    - name: bush
      area: {box: [1.5, 1.0, 2.5, 1.6]}
      cover: plants
      ground: hard
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [3.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: oracle}
limits: {sim_time: 40}
