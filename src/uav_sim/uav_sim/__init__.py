"""Kinematic fixed-wing UAV and moving-obstacle simulator that owns simulated time."""
