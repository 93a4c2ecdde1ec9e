# backstep_tracker parameters (schema: src/backstep_tracker/backstep_tracker/config.py)
backstep_tracker:
  ros__parameters:
    law: 'backstepping_tuned'  # path-following law
    cruise_speed: 50.0  # the speed command [m/s]
    yaw_rate_limit: 0.5  # the command saturation |omega| <= yaw_rate_limit [rad/s]
    k_s: 1.0  # virtual-target gain k of s_dot = v cos psi_e - k x_e [1/s]
    lambda1: 0.01  # paper lambda1 of (15), weight of z1 [1/s]
    lambda2: 17.0  # paper lambda2 of (20), gain on z2 [1/s]
    psi_d_dot_method: 'solve'  # paper law: psi_d_dot by exact solve or filtered derivative
    solve_epsilon: 1.0  # regularization of the exact solve, b/(b^2+eps^2) [m^2/s]
    filter_tau: 0.1  # time constant of the filtered psi_d_dot [s]
    tuned_lookahead: 150.0  # tuned backstepping: Delta of psi_d = atan(y_e/Delta) [m]
    tuned_gamma: 2e-05  # tuned backstepping: weight 1/gamma of z2^2/2 in V2 [1/m^2]
    tuned_lambda2: 3.0  # tuned backstepping: gain on z2 [1/s]
    lsp_theta_a: 0.8  # LSP approach angle theta_a [rad]
    lsp_k_delta: 0.01  # LSP k_delta of tanh(k_delta y_e) [1/m]
    lsp_gamma: 2e-05  # LSP gamma of the cross term [1/m^2]
    lsp_k2: 3.0  # LSP heading gain k2 [1/s]
    l1_distance: 120.0  # L1 guidance distance L1 [m]
    pp_lookahead: 120.0  # pure pursuit look-ahead arc length [m]
    hold_gain: 1.0  # heading-hold gain after the goal [1/s]
    use_beta_dot: false  # feed the measured sideslip rate beta_dot forward
    polyline_chord: 5.0  # chord h of the polyline curvature estimate [m]
    rate: 50.0  # command rate of the timer [Hz]
    odom_timeout: 0.5  # odometry older than this gives the safe command [s]
    command_on_odom: true  # also publish a command on every odometry message (lockstep); the timer then only runs the watchdog
    plain_twist: false  # publish geometry_msgs/Twist instead of TwistStamped
