"""Named tolerances of the backstep_tracker tests (units in brackets)."""

ATOL_POSITION = 1e-9        # [m] exact geometry (projection, evaluation)
ATOL_PROJECTION = 1e-6      # [m] Newton-refined closest point
RTOL_CHORD_CURVATURE = 5e-3  # polyline curvature on a circle sampled every 2 m, chord 5 m
ATOL_CHORD_HEADING = 1e-3   # [rad] heading of the polyline estimate on a circle
RTOL_FINITE_DIFFERENCE = 1e-5  # central differences (h = 1e-3 s) against the error model
ATOL_FEEDFORWARD = 1e-12    # [rad/s] zero error -> curvature feed-forward
ATOL_LYAPUNOV = 1e-9        # relative increase of V2 allowed per step (round-off)
CONVERGED_CROSS_TRACK = 0.5  # [m] |y_e| after the transient
CONVERGED_HEADING = 0.02    # [rad] |psi_e| after the transient
POLYLINE_VS_EXACT = 0.05    # [m] max difference of cross-track histories, polyline vs exact
