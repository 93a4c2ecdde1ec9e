"""Named tolerances of the uav_eval tests (in addition to tests/tolerances.py)."""

ATOL_FASTPATH_XY = 1e-9       # [m] FastPHPath against PHPath.evaluate (measured ~3e-11 m)
ATOL_FASTPATH_ANGLE = 1e-9    # [rad] heading, same comparison (measured ~3e-13 rad)
ATOL_FASTPATH_KAPPA = 1e-12   # [1/m] curvature, same comparison (measured ~1e-15 1/m)
ATOL_LOCATE = 1e-5            # [m] Newton locate against golden section (stops at 1e-6 m)
RTOL_WILSON = 1e-12           # Wilson interval against scipy's closed form
