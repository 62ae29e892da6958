"""arto-exec: cockpit functional tests with a UR5e cobot, validated from force/torque recordings."""

__version__ = "0.1.0"
