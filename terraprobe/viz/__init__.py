"""Pictures and recordings of a mission: map.png (paper figure 6 colours) and rerun .rrd.

Importing this package needs numpy only: Pillow is imported when a picture is drawn and rerun-sdk
when a :class:`RerunRecorder` is made (both in the ``viz`` extra).
"""

from terraprobe.viz.colors import colorize_traversability, grid_to_image
from terraprobe.viz.png import MapLayout, map_layout, render_map, save_map_png
from terraprobe.viz.recorder import Every, NullRecorder, Recorder, RerunRecorder
from terraprobe.viz.rrd import RecordingError, entity_paths, verify

__all__ = [
    "Every",
    "MapLayout",
    "NullRecorder",
    "Recorder",
    "RecordingError",
    "RerunRecorder",
    "colorize_traversability",
    "entity_paths",
    "grid_to_image",
    "map_layout",
    "render_map",
    "save_map_png",
    "verify",
]
