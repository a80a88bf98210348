terraprobe: 1
name: soft-but-walkable
description: >
  Grass over soft, springy soil. The probe reads a force between the soft and hard bands
  (C between 0.2 and 0.75, traversability 1 - C above the lethal 0.2), so the robot walks on
  across the grass and reaches the goal without falling. A press from the hard ground before the
  grass reads about 50 N (C ~ 0.5); one made standing on the soft soil reads 30-40 N (C up to
  0.7), the robot's own stance giving way a little under the press.
seed: 0
world:
  bounds: [-1.0, -4.0, 10.0, 4.0]
  ground: hard
  patches:
    - name: grass-on-soft-soil
      area: {box: [3.5, -3.6, 5.5, 3.6]}
      cover: plants
      ground: soft
robot: {start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [8.5, 0.0], tolerance: 0.3}
plugins:
  # hsv, not learned: the suite runs this mission twice (the same seed, the same run), and both
  # segmenters meet the expect: below (`terraprobe bench missions --segmenters hsv,learned`)
  segmenter: {use: hsv}
limits: {sim_time: 200}
expect:
  outcome: reached
  probed: [grass-on-soft-soil]
  entered: [grass-on-soft-soil]
  collapsibility: {grass-on-soft-soil: [0.2, 0.75]}
