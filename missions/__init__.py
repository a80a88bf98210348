"""Missions bundled with terraprobe (YAML files), found by name with terraprobe.loader.find_mission."""
