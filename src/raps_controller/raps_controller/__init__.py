"""RAPS energy supervisor: PI speed control, seed 000 power management, mission profiles and loads."""
