"""workbench: integrated path planning and adaptive trajectory tracking (IPC-APTC)."""

__version__ = "0.1.0"
