"""Velocity-obstacle (collision cone) avoider that publishes interrupt points."""
