# The paper's section 5 mission: start (0, 0, pi/9), goal (200, 500, 17 pi/18), 50 m/s, one
# obstacle of radius 20 m at 40 m/s, 6.6 deg, detection range 100 m. Run it with `uav-mission`.
# Format: README.md (uav-mission). Params files are relative to this file.
name: paper_section5
description: Section 5 of the paper, four nodes in lockstep over DDS.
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
