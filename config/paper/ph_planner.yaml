# ph_planner in the paper's section 5 mission; defaults in src/ph_planner/ph_planner/config.py.
# R_s and kappa_max are our completion of section 5 (ERRATA 2.3), the same in every node.
/**:
  ros__parameters:
    use_sim_time: true
    start_x: 0.0
    start_y: 0.0
    start_yaw: 0.3490658503988659  # pi/9
    start_from_odom: false
    goal_x: 200.0
    goal_y: 500.0
    goal_yaw: 2.9670597283903604   # 17 pi/18
    plan_on_start: true
    cruise_speed: 50.0
    kappa_max: 0.01               # our choice (the paper gives none): 0.5 rad/s at 50 m/s
    safety_radius: 5.0            # R_s, the paper gives none; one for the whole stack
    g2_replan: true
