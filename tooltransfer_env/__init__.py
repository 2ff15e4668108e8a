"""tooltransfer_env: a MuJoCo benchmark for robot tool transfer."""

__version__ = "0.1.0"
