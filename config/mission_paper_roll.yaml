# The paper's section 5 mission flown by a roll-limited UAV (issue 18): the same four nodes and
# scenario as mission_paper.yaml, and a vehicle whose yaw rate cannot jump.
# Roll rate p_max = 180 deg/s (an agile small fixed-wing UAV) at v = 50 m/s: in a coordinated
# turn omega = g tan(phi) / v, so the yaw acceleration is at most g p_max / v = 9.81 pi / 50
# = 0.616 rad/s^2 (at phi = 0, where it is smallest). The planner's transition segments then
# change the curvature at most 0.616 / 50^2 = 2.46e-4 1/m^2 (kappa 0 -> 0.01 in 41 m), every
# join of a replan is made G2 whatever it costs in length (g2_join_cost), every segment (not
# only the transitions) keeps that curvature rate where the design finds one
# (bound_segment_rates), the nominal path starts straight like the UAV (first_plan_g2), and the
# tracker's command moves at most 0.616 rad/s^2 x 20 ms per step; the avoider's bands ramp
# the turn rate in at 0.616 rad/s^2 from the one flown. Format: README.md
# (uav-mission). The section 5 table of README.md has what this flies beside the ideal vehicle.
name: paper_section5_roll_limited
description: Section 5 of the paper with a roll-limited vehicle (yaw acceleration 0.616 rad/s^2).
facts: paper/facts.yaml   # R_s, kappa_max, cruise_speed, yaw_rate_limit, for every node
# The printed decision of section 5 that the result and its table show beside ours.
reference: {source: "paper, section 5", interrupt_point: [215.0, 200.0], turn_angle_deg: 76.4}
nodes:
  uav_sim:
    package: uav_sim
    executable: uav_sim_node
    params: [paper/uav_sim.yaml]
    parameters: {yaw_accel_limit: 0.616}
  ph_planner:
    package: ph_planner
    executable: ph_planner_node
    params: [paper/ph_planner.yaml]
    parameters: {kappa_rate_max: 0.0002464, g2_join_cost: 1.0e+9, first_plan_g2: true,
                 bound_segment_rates: true}
  vo_avoider:
    package: vo_avoider
    executable: vo_avoider_node
    params: [paper/vo_avoider.yaml]
    parameters: {kappa_rate_max: 0.0002464, g2_join_cost: 1.0e+9, yaw_accel_limit: 0.616,
                 bound_segment_rates: true}
  backstep_tracker:
    package: backstep_tracker
    executable: backstep_tracker_node
    params: [paper/backstep_tracker.yaml]
    parameters: {yaw_accel_limit: 0.616}
scenario:
  mode: lockstep
  timeout: 60.0
  wall_timeout: 300.0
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
  dir: null
  topics: []
  exclude: null
result: null
