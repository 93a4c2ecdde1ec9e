# ph_planner in the paper's section 5 mission; defaults in src/ph_planner/ph_planner/config.py.
# R_s, kappa_max and the cruise speed, shared with the other nodes, are in facts.yaml.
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
    g2_replan: true
