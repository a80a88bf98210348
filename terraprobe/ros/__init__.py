"""ROS 2 without ROS (DESIGN section 9): Nav2 maps, rosbag2 MCAP recordings, bags read back.

:mod:`.occupancy` (traversability -> Nav2's occupancy values) and :mod:`.map_server` (map.yaml +
map.pgm) need nothing beyond numpy. :mod:`.messages`, :mod:`.bag` and :mod:`.bag_reader` need
``rosbags`` (the ``ros`` extra): pure Python, no ROS installation.
"""
