# Parameters of the vo_avoider node (names and ranges: src/vo_avoider/vo_avoider/config.py).
vo_avoider:
  ros__parameters:
    detection_range: 100.0          # sensor range r [m]
    safety_radius: 5.0              # R_s [m]; R_i = R_obstacle + R_s; as in uav_sim, ph_planner
    q_margin: 0.0                   # R of Q = R_i + q_margin [m]
    kappa_max: 0.01                 # curvature bound of replanned paths [1/m]
    cruise_speed: 50.0              # fallback speed [m/s]
    min_speed: 1.0                  # odometry speed below this uses `cruise_speed` [m/s]
    turn_side_rule: opposite_obstacle_velocity   # or less_angle
    q_heading: turned               # or chord
    max_turn: 3.141592653589793     # largest usable turn per side [rad]
    verify: true
    use_start_curvature: true
    clearance_margin: 5.0           # a verified path must clear R_i by this [m]
    margin_step: 20.0               # verification margin step [m]
    later_step: 0.25                # verification later-Q step (fraction of t)
    publish_unverified: true
    maneuver_speed: 2.0             # [m/s]
    maneuver_distance: 10.0         # [m]
    status_period: 0.5              # [s]
    warn_period: 2.0                # [s]
