# The paper's section 5 mission flown with the paper's decision rule (section 2.3 with our
# space-time verification: vo_avoider `decision: paper`) instead of the default heading bands.
# `uav-mission config/mission_paper_method.yaml`; the default mission is mission_paper.yaml.
# Format: README.md (uav-mission). Params files are relative to this file.
name: paper_section5_paper_method
description: Section 5 of the paper flown with the paper's own decision (section 2.3, verified), four nodes in lockstep.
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
  # The paper's obstacle: radius 20 m, 40 m/s at 6.6 deg. Its start is not in the paper
  # (ERRATA 2.3): fitted by tests/vo_avoider/paper_fit.py so that the printed method comes as
  # close as it can to Q = (215, 200), alpha = 76.4 deg with R_s = 5 m (docs/vo_avoider.md).
  # These are the completed section 5's numbers, here and in paper/*.yaml only.
  obstacles: {x: [-38.94212506], y: [179.20346632], vx: [39.73491062401586], vy: [4.597486019714664], radius: [20.0]}
recording:
  enabled: true
  dir: null              # null: <run folder>/bag
  topics: []             # empty: all topics
  exclude: null
result: null             # null: <run folder>/result.json
