# backstep_tracker in the paper's section 5 mission; defaults in
# src/backstep_tracker/backstep_tracker/config.py. The speed and the yaw-rate limit: facts.yaml.
/**:
  ros__parameters:
    use_sim_time: true
    law: 'backstepping_tuned'
    command_on_odom: true         # one command per odometry message, stamped like it
    step_topic: 'tracker/step'    # lockstep acknowledgements (uav_sim lockstep_wait_topics)
    path_source: 'ph'             # only the planner's exact segments (deterministic start)
