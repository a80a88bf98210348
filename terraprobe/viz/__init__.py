"""Pictures and recordings of a mission: map.png (paper figure 6 colours) and rerun .rrd."""
