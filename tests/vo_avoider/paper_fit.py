"""
Least-squares fit of the section 5 obstacle start (run by hand: python paper_fit.py).

Not a test. The paper does not give the obstacle's start (ERRATA "Section 2.3"); this script
chooses the start O_0 (and reports the residuals) so that the printed method, applied at the
detection point on the nominal PH path (plan_path, kappa_max of the scenario), gives Q and
alpha closest to the paper's (215, 200) and 76.4 deg anticlockwise. Residuals are weighted
1 m ~ 1 deg. R_s and q_margin stay as the mission sets them (R = R_i = 20 m). Paste the
printed start into the scenario.obstacles of config/mission_paper.yaml (and of
mission_paper_method.yaml and mission_paper_roll.yaml).
"""

import math
from pathlib import Path
import sys

import numpy as np
from scipy.optimize import minimize

from ph_planner.path import plan_path
from vo_avoider.interrupt import decide
from vo_avoider.threats import first_detection


def paper_scenario(*args, **kwargs):
    """Return tests/paper_scenario.py's scenario (config/mission_paper.yaml's numbers)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))   # the repository root
    from tests.paper_scenario import paper_scenario as read
    return read(*args, **kwargs)


def printed_decision(sc, obstacle_start, path=None):
    """Return (detection time, UAV pose, obstacle position, Decision) of a scenario."""
    cfg = sc.config
    if path is None:
        path = plan_path([sc.start, sc.goal], cfg.kappa_max).path
    radius = sc.combined_radius
    td = first_detection(path, sc.speed, obstacle_start, sc.obstacle_velocity, radius,
                         cfg.detection_range)
    if not math.isfinite(td):
        return td, None, None, None
    x, y, h, _ = (float(v) for v in path.evaluate(td * sc.speed))
    o = np.asarray(obstacle_start) + np.asarray(sc.obstacle_velocity) * td
    d = decide((x, y), h, sc.speed, [o], [sc.obstacle_velocity], [radius], cfg)
    return td, np.array([x, y, h]), o, d


def residuals(sc, obstacle_start, path):
    _, _, _, d = printed_decision(sc, obstacle_start, path)
    if d is None or not d.needed:
        return None
    return np.array([d.q[0] - sc.paper_q[0], d.q[1] - sc.paper_q[1],
                     math.degrees(d.side * d.alpha - sc.paper_alpha)])


def fit(starts=((-34.3, 176.8), (-40.0, 185.0), (-49.8, 196.6))):
    sc = paper_scenario()
    path = plan_path([sc.start, sc.goal], sc.config.kappa_max).path

    def cost(z):
        r = residuals(sc, z, path)
        return 1e6 if r is None else float(r @ r)

    best = None
    for s in starts:
        res = minimize(cost, np.array(s, float), method='Nelder-Mead',
                       options={'xatol': 1e-8, 'fatol': 1e-12, 'maxiter': 2000})
        if best is None or res.fun < best.fun:
            best = res
    return best.x, residuals(sc, best.x, path)


if __name__ == '__main__':
    start, res = fit()
    sys.stdout.write(f'PAPER_OBSTACLE_START = ({start[0]!r}, {start[1]!r})\n'
                     f'residuals Q_x, Q_y [m], alpha [deg] = {res.tolist()}\n')
