# Regression (#14 item 6, found in the force-fault matrix: collapsible ground, seed 3, every fault
# that makes a press unbelievable): the robot gives up on the puddle it cannot measure, turns away
# to walk round it, and stands beside ground about 0.4 m from its feet that its camera never sees
# from there ("stays unseen: planning around it" every 2 s until the time limit). The progress
# checker trips after 15 s; backing up 0.8 m along its own trail lets the camera see that ground.
terraprobe: 1
name: unseen-beside-the-feet
description: >
  A puddle over collapsible ground across the line, a force sensor stuck at 120 N: every press is
  disbelieved and the puddle avoided. The robot stalls beside unseen ground, backs up, sees it,
  and walks round the puddle to the goal.
seed: 3
world:
  bounds: [-1.0, -4.0, 7.0, 4.0]
  ground: hard
  patches:
    - name: puddle
      area: {box: [2.0, -1.5, 3.5, 1.5]}
      cover: water
      ground: collapsible
robot: {start: [0.0, 0.0, 0.0]}
goal: {position: [5.5, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: oracle}
  rig: {use: pybullet}
  force_sensor: {use: faulty, with: {faults: [{kind: stuck, value: 120.0}]}}
limits: {sim_time: 120}
expect:
  outcome: reached
  avoided: [puddle]
