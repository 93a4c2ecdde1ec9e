# The paper's section 5 mission with an EXACT fit of the printed result: the paper prints
# Q = (215, 200) and alpha = 76.4 deg anticlockwise but neither the obstacle's start nor the
# nominal path's tangent lengths. bench/section5_fit.py finds exact fits once the tangent
# lengths are free (docs/vo_avoider.md, "Section 5 of the paper"); this one keeps R_s = 5 m and
# the printed obstacle heading 6.6 deg at 40 m/s and fixes eps_s = 320 m:
#   O_0 = (-30.5940, 171.5838) m, eps_g = 725.2807 m (max|kappa| 0.00843 1/m).
# Flown with the paper's own decision (decision: paper); the same with the default bands:
# config/mission_paper_exact_bands.yaml.
name: paper_section5_exact_fit_paper_method
description: Section 5 with the exact fit of the printed Q and alpha, flown with the paper's own decision (section 2.3, verified).
facts: paper/facts.yaml   # R_s, kappa_max, cruise_speed, yaw_rate_limit, for every node
# The printed decision of section 5 that the result and its table show beside ours.
reference: {source: "paper, section 5", interrupt_point: [215.0, 200.0], turn_angle_deg: 76.4}
nodes:
  uav_sim:
    package: uav_sim
    executable: uav_sim_node
    params: [paper/uav_sim.yaml]
  ph_planner:
    package: ph_planner
    executable: ph_planner_node
    params: [paper/ph_planner.yaml]
    parameters: {nominal_eps_start: 320.0, nominal_eps_goal: 725.28069537}
  vo_avoider:
    package: vo_avoider
    executable: vo_avoider_node
    params: [paper/vo_avoider.yaml]
    parameters: {decision: paper}
  backstep_tracker:
    package: backstep_tracker
    executable: backstep_tracker_node
    params: [paper/backstep_tracker.yaml]
scenario:
  mode: lockstep
  timeout: 60.0          # simulated seconds
  wall_timeout: 300.0    # the orchestrator gives up after this wall time
  startup_timeout: 60.0
  seed: 0
  sim_node: uav_sim
  # The exact fit's obstacle (above); R_s and kappa_max: paper/facts.yaml; detection range:
  # paper/vo_avoider.yaml.
  obstacles: {x: [-30.59399793], y: [171.58380494], vx: [39.73491062], vy: [4.59748602], radius: [20.0]}
recording:
  enabled: true
  dir: null              # null: <run folder>/bag
  topics: []             # empty: all topics
  exclude: null
result: null             # null: <run folder>/result.json
