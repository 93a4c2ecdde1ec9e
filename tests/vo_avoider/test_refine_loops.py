"""
The Dubins-aware refinement of screened candidates prices the first leg too (ours).

A Q too close for the realization's Dubins turn (radius DUBINS_INFLATION x the tightest turn)
to reach its heading directly is realized with a full loop first: in the evaluation's encounter
1:576 a 1831 m path for a 609 m route, which timed out. Such a candidate must not rank among
the ones that clear.
"""

import math

import numpy as np
import pytest

from ph_planner.dubins import sample, shortest
from vo_avoider.avoider import DUBINS_INFLATION
from vo_avoider.bands import heading_bands
from vo_avoider.screening import Candidates, refine

SPEED, RATE = 40.0, 0.4                  # a 100 m turn; the realization's Dubins radius 120 m
RADIUS = DUBINS_INFLATION * SPEED / RATE
GOAL = np.array([3000.0, 1500.0, 0.0])


def _candidates(bands, k, t_q):
    i = 0 if bands.headings[0, k] > 0 else 1         # the anticlockwise sense
    t_turn = bands.turn_times[i, k]
    q = bands.ends[i, k] + bands.velocities[i, k] * (t_q - t_turn)
    one = np.array
    return Candidates(one([i]), one([k]), one([t_q]), q[None, :], one([math.inf]),
                      one([SPEED * t_q]), one([math.inf])), i


@pytest.mark.parametrize('amount_deg', [60, 90, 120])
def test_a_q_at_the_end_of_the_turn_is_a_loop_and_a_later_one_is_not(amount_deg):
    none = np.zeros((0, 2))
    bands = heading_bands((0.0, 0.0), 0.0, SPEED, none, none, np.zeros(0), RATE, 5.0, 30.0)
    k = int(round(math.radians(amount_deg) / bands.step))
    assert bands.headings[0, k] == pytest.approx(math.radians(amount_deg))
    for t_after, loops in ((0.2, True), (15.0, False)):
        cands, i = _candidates(bands, k, bands.turn_times[0, k] + t_after)
        clear, length = refine(cands, [0], bands, SPEED, none, none, np.zeros(0), GOAL, RADIUS)
        q = (float(cands.q[0, 0]), float(cands.q[0, 1]), float(bands.headings[i, k]))
        word, pieces = shortest((0.0, 0.0, 0.0), q, RADIUS)
        pts, _ = sample((0.0, 0.0, 0.0), word, pieces, RADIUS, 1.0)
        # independent of the rule: the heading swept along the sampled Dubins path
        h = np.unwrap(np.arctan2(np.diff(pts[:, 1]), np.diff(pts[:, 0])))
        swept = float(np.sum(np.abs(np.diff(h))))
        back = sum(shortest(q, GOAL, RADIUS)[1])
        if loops:
            assert swept > math.radians(amount_deg) + math.pi / 2
            assert clear[0] == -math.inf
            assert length[0] == pytest.approx(sum(pieces) + back)   # the loop is priced
            assert length[0] > SPEED * cands.t_q[0] + back + 300.0
        else:
            assert swept < math.radians(amount_deg) + 0.2
            assert clear[0] == math.inf                              # nothing in range
