"""Named tolerances of the vo_avoider tests (tests/tolerances.py holds the shared ones)."""

ATOL_ANGLE = 1e-9          # [rad] turn angles solved in closed form (the 1e-9 rad)
RTOL_ALGEBRA = 1e-12       # closed-form identities
ATOL_TIME = 1e-9           # [s] time to collision against an independent root
ATOL_POINT = 1e-9          # [m] points of rotated / mirrored scenes (scaled by 1000 m scenes)
ATOL_REGRESSION = 1e-6     # pinned regression numbers (see the comment at each one)
