# Regression (#14, found on generated scene paper-2026-s001): plants over a 0.6 m pit. Presses
# a tenth of a metre inside the pit's edge read 38-51 N (C 0.5-0.6, "soft"), and two of them
# agreed: the robot walked in and fell. An intermediate reading is now confirmed only with a
# press 0.25 m deep in the region (probing.confirm_depth): here that press finds the pit and the
# robot walks round. (Until stands were tested against the costmap's own inflation, no stand
# reached that deep, and the region was given up on.) A firm press on the pit's far rim is doubt.
terraprobe: 1
name: pit-rim-presses
description: >
  Plants over a 0.6 m deep pit, 6.4 m across the line to the goal with 1.8 m of hard ground
  either side of it. The first press lands near the pit's rim and reads about half the force of
  hard ground. No press beside it may confirm that: the next lands 0.25 m deep, finds the pit,
  and the robot goes round.
seed: 1579578906
world:
  bounds: [-1.0, -5.0, 12.0, 5.0]
  ground: hard
  patches:
    - name: covered-pit
      area: {box: [4.86, -3.21, 6.79, 3.18]}
      cover: plants
      ground: pit
      depth: 0.6
robot: {model: aliengo, start: [0.0, 0.0, 0.0], speed: 0.4}
goal: {position: [11.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: hsv}
  force_sensor: {use: sim, with: {noise_std: 1.5}}
tree: default
limits: {sim_time: 200}
expect:
  outcome: reached
  probed: [covered-pit]
  avoided: [covered-pit]
