"""The pybullet rig: an AlienGo quadruped with a 2-DoF probing arm and an RGB-D camera.

Import-light on purpose: nothing here imports pybullet; :mod:`terraprobe.sim.plugin` registers
the rig and :mod:`terraprobe.sim.rig` (which needs pybullet) is imported only when a rig is built.
"""
