# The paper's section 5 mission flown with the paper's decision rule (section 2.3 with our
# space-time verification: vo_avoider `decision: paper`) instead of the default heading bands.
# `uav-mission config/mission_paper_method.yaml`; the default mission is mission_paper.yaml.
# Format: README.md (uav-mission). Params files are relative to this file.
name: paper_section5_paper_method
description: Section 5 of the paper flown with the paper's own decision (section 2.3, verified), four nodes in lockstep.
nodes:
  uav_sim:
    package: uav_sim
    executable: uav_sim_node
    params: [paper/uav_sim.yaml]
  ph_planner:
    package: ph_planner
    executable: ph_planner_node
    params: [paper/ph_planner.yaml]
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
  # Obstacle start/velocity/radius, R_s, kappa_max, detection range from
  # vo_avoider.config.paper_scenario() (the completed section 5, README.md (vo_avoider)).
  paper_scenario: true
  # obstacles: {x: [...], y: [...], vx: [...], vy: [...], radius: [...]}  (overrides the sim's)
recording:
  enabled: true
  dir: null              # null: <run folder>/bag
  topics: []             # empty: all topics
  exclude: null
result: null             # null: <run folder>/result.json
