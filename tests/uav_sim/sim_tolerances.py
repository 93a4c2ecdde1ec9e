"""Named tolerances of the uav_sim tests (in addition to tests/tolerances.py)."""

ATOL_STRAIGHT = 1e-9      # [m] straight flight, 1000 steps: only rounding error
ATOL_CIRCLE = 1e-6        # [m] RK4 at dt = 0.02 s on a 250 m circle for 60 s (measured ~1e-8)
ATOL_LAG = 1e-8           # [rad/s] RK4 lag against exp(-t/tau) at dt/tau = 0.04
RK4_RATIO_MIN = 12.0      # halving dt cuts a fourth-order error 16x (HOUSE_STYLE section 5)
RK4_RATIO_MAX = 20.0
RTOL_STATISTICS = 0.03    # sample statistics over 2e5 seeded draws (std of the estimate ~0.3 %)
ATOL_EVENT_TIME = 1e-9    # [s] event times against the closed form
ATOL_EVENT_POS = 1e-7     # [m]
