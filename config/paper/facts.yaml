# The mission facts of the paper's section 5 mission: the numbers several nodes share, set once
# here for every node (uav_common/facts.py; a mission's `facts:` key, or the first
# --params-file of a node started by hand). A node ignores the facts it does not read.
/**:
  ros__parameters:
    # R_s: the paper gives none; ours, one for the whole stack (ERRATA 2.3); R_i = R_obs + R_s.
    safety_radius: 5.0
    # Our choice (the paper gives none): turn radius 100 m, 0.5 rad/s at 50 m/s.
    kappa_max: 0.01
    # The paper's speed.
    cruise_speed: 50.0
    # 0.6 rad/s: the plans use kappa_max v = 0.5 rad/s, which leaves 0.1 rad/s for feedback.
    yaw_rate_limit: 0.6
