"""terraprobe package (see DESIGN section 1)."""
