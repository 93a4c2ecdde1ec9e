# ph_planner parameters (schema and ranges: src/ph_planner/ph_planner/config.py).
# Doubles carry a decimal point (rclpy types each parameter from its default).
ph_planner:
  ros__parameters:
    # The paper's section 5 poses: (0, 0, pi/9) -> (200, 500, 17 pi/18).
    start_x: 0.0
    start_y: 0.0
    start_yaw: 0.3490658503988659
    start_from_odom: false      # true: plan from the first odometry instead of start_*
    goal_x: 200.0
    goal_y: 500.0
    goal_yaw: 2.9670597283903604
    plan_on_start: true
    # Not given by the paper (ERRATA 2.3): a 100 m turn radius. At 50 m/s that is a 0.5 rad/s
    # yaw rate and a 68.6 deg coordinated bank; the paper's own poses cannot be joined with less
    # than max|kappa| = 0.00565 1/m (177 m), so a 255 m (45 deg bank) radius is infeasible here.
    kappa_max: 0.01
    cruise_speed: 50.0
    eps_min_ratio: 0.1          # tangent-length search box, as multiples of each chord
    eps_max_ratio: 3.0
    objective: length           # or bending_energy
    g2_replan: true             # replans match the curvature flown at the detection point
    sample_spacing: 2.0         # [m] between poses of planned_path
    frame_id: map
    safety_radius: 5.0          # R_s [m]; must equal the simulator's and the avoider's
    # Known static obstacles (none in the paper's scenario), e.g.:
    # obstacles_x: [150.0]
    # obstacles_y: [150.0]
    # obstacles_radius: [20.0]
