# vo_avoider in the paper's section 5 mission. Detection range 100 m is the paper's; q_margin
# our completion (ERRATA 2.3). R_s, kappa_max, the speed and the yaw-rate limit: facts.yaml.
/**:
  ros__parameters:
    use_sim_time: true
    detection_range: 100.0
    q_margin: 0.0                 # R of Q = R_i (docs/vo_avoider.md, section 5)
    turn_side_rule: 'opposite_obstacle_velocity'
    # lockstep (uav_sim lockstep_timeout 10 s): a late obstacle cloud is waited for, so that a
    # loaded machine cannot change the decision (docs/vo_avoider.md, pair_wait)
    pair_wait: 2.0
