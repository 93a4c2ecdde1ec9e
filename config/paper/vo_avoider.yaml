# vo_avoider in the paper's section 5 mission: vo_avoider.config.paper_scenario().config.
# R_s, kappa_max (and for the avoider q_margin, detection range) come from
# vo_avoider.config.paper_scenario() through scenario.paper_scenario in mission_paper.yaml.
/**:
  ros__parameters:
    use_sim_time: true
    speed: 50.0
    turn_side_rule: 'opposite_obstacle_velocity'
    # lockstep (uav_sim lockstep_timeout 10 s): a late obstacle cloud is waited for, so that a
    # loaded machine cannot change the decision (docs/vo_avoider.md, pair_wait)
    pair_wait: 2.0
