# uav_sim in the paper's section 5 mission (config/mission_paper.yaml). Only what differs from
# the node's defaults (src/uav_sim/uav_sim/config.py) or matters to the scenario is listed;
# R_s, the speed and the yaw-rate limit are in facts.yaml.
# The obstacle (start, velocity, radius) is the mission file's scenario.obstacles (its start
# is fitted so that the printed method comes close to Q = (215, 200), alpha = 76.4 deg:
# docs/vo_avoider.md).
/**:
  ros__parameters:
    x0: 0.0
    y0: 0.0
    yaw0: 0.3490658503988659      # pi/9
    goal_x: 200.0
    goal_y: 500.0
    goal_tolerance: 10.0
    timeout: 60.0
    seed: 0
    dt: 0.02
    mode: lockstep
    # Wall time a lockstep step may wait for every node before holding the last command (a
    # counted fallback, which breaks determinism). It must exceed the slowest decision: the
    # paper's verified ladder (up to 24 PH replans, with their G2 transitions) took up to 3.7 s
    # on the 2-core machine (docs/BENCHMARKS.md); a dead node is reported by uav-mission anyway.
    lockstep_timeout: 10.0
    # Lockstep handshake (README.md (uav-mission)): the tracker acknowledges every step and every
    # new path on tracker/step; the avoider acknowledges every step on vo_avoider/step.
    lockstep_wait_topics: ['tracker/step', 'vo_avoider/step']
    lockstep_path_topic: 'tracker/step'
    start_topic: 'uav_sim/start'  # the orchestrator's go, once every node is in the graph
    start_when_subscribed: true
    markers_period: 0.5
    status_period: 0.2
