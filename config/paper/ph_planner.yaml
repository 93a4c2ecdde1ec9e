# ph_planner in the paper's section 5 mission; defaults in src/ph_planner/ph_planner/config.py.
# R_s, kappa_max (and for the avoider q_margin, detection range) come from
# vo_avoider.config.paper_scenario() through scenario.paper_scenario in mission_paper.yaml.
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
    g2_replan: true
