# The paper's section 5 mission: start (0, 0, pi/9), goal (200, 500, 17 pi/18), 50 m/s, one
# obstacle of radius 20 m at 40 m/s, 6.6 deg, detection range 100 m. Run it with `uav-mission`.
# Format: README.md (uav-mission). Params files are relative to this file.
name: paper_section5
description: Section 5 of the paper, four nodes in lockstep over DDS.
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
