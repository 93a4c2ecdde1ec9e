"""Curvature-bounded Pythagorean-Hodograph quintic path planner."""
