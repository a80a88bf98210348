"""terraprobe-example: a complete third-party terraprobe plugin (see README.md)."""

__version__ = "0.1.0"
