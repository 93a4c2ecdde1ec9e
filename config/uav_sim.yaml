# uav_sim parameters: the paper's section 5 scenario (README.md (uav_sim) has the full table).
# Doubles carry a decimal point (rclpy types each parameter from its default).
uav_sim:
  ros__parameters:
    # Start pose P_s = (0, 0, pi/9) and goal P_f = (200, 500); speed 50.
    x0: 0.0
    y0: 0.0
    yaw0: 0.3490658503988659
    cruise_speed: 50.0
    speed_from_cmd: false
    dt: 0.02
    # Not given by the paper (ERRATA 2.3): 0.5 rad/s is a 100 m turn radius at 50 m/s.
    yaw_rate_limit: 0.5
    yaw_rate_tau: 0.0
    # Disturbances: off by default (the paper gives no model).
    wind_x: 0.0
    wind_y: 0.0
    gust_std: 0.0
    gust_tau: 2.0
    sideslip_amplitude: 0.0
    sideslip_frequency: 0.0
    sideslip_phase: 0.0
    speed_error: 0.0
    seed: 0
    goal_x: 200.0
    goal_y: 500.0
    goal_tolerance: 10.0
    # R_s is not given by the paper; must equal the VO avoider's and the planner's R_s.
    safety_radius: 5.0
    timeout: 60.0
    # The paper's obstacle: radius 20, speed 40 at 6.6 deg from the x axis.
    # The start is not in the paper (ERRATA 2.3): this is the fitted one of
    # config/mission_paper.yaml (README, vo_avoider, section 5), with which the
    # printed method gives Q = (203.4, 207.2), alpha = 74.5 deg (paper: (215, 200), 76.4 deg).
    obstacles:
      x: [-38.94212506]
      y: [179.20346632]
      vx: [39.73491062401586]
      vy: [4.597486019714664]
      radius: [20.0]
    feed_position_std: 0.0
    feed_velocity_std: 0.0
    feed_dropout: 0.0
    mode: realtime
    lockstep_timeout: 0.5
    start_when_subscribed: true
    markers_period: 0.5
    status_period: 0.2
