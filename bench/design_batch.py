"""
60 curvature-bounded designs of random pose pairs (seed 0, chord 300-900 m), for A/B timing.

Run it under ``farm-bench --vs`` against another checkout on ``PYTHONPATH`` to compare the
design's cost between two versions of ``ph_planner.design`` (docs/BENCHMARKS.md, PH planner).
"""

import argparse
import math

import numpy as np

from ph_planner.design import InfeasibleCurvatureError, design_segment


def main():
    """Design the 60 segments (infeasible ones count too: their search is the same)."""
    rng = np.random.default_rng(0)
    for _ in range(60):
        chord, bearing = rng.uniform(300.0, 900.0), rng.uniform(-math.pi, math.pi)
        start = (0.0, 0.0, rng.uniform(-math.pi, math.pi))
        goal = (chord * math.cos(bearing), chord * math.sin(bearing),
                rng.uniform(-math.pi, math.pi))
        try:
            design_segment(start, goal, 0.01)
        except InfeasibleCurvatureError:
            pass


if __name__ == '__main__':
    argparse.ArgumentParser(description=__doc__.strip().splitlines()[0]).parse_args()
    main()
