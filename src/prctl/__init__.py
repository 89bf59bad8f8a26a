"""prctl: real-time DAQ controller for a two-axis prismatic-revolute manipulator."""

__version__ = "0.1.0"
