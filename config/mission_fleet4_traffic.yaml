# The circle swap of config/mission_fleet4.yaml without the fleet plan: every planner plans
# its straight path, all four meet at the centre at t = 12.5 s, and the avoiders resolve it
# alone, each seeing the others as traffic and giving way to the right (vo_avoider
# traffic_rule: right), so that the four circle the centre the same way, like a roundabout.
# Run it with `uav-mission mission_fleet4_traffic.yaml`. Format: docs/uav_bringup.md.
name: fleet4_circle_swap_traffic
description: Circle swap of four UAVs resolved by the avoiders alone (traffic, right of way).
facts: paper/facts.yaml   # R_s, kappa_max, cruise_speed, yaw_rate_limit, for every node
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
    parameters: {detection_range: 600.0}   # traffic reports (ADS-B) reach farther than 100 m
  backstep_tracker:
    package: backstep_tracker
    executable: backstep_tracker_node
    params: [paper/backstep_tracker.yaml]
vehicles:
  - {name: uav1, start: [500.0, 0.0, 3.141592653589793], goal: [-500.0, 0.0, 3.141592653589793], speed: 40.0}
  - {name: uav2, start: [0.0, 500.0, -1.5707963267948966], goal: [0.0, -500.0, -1.5707963267948966], speed: 40.0}
  - {name: uav3, start: [-500.0, 0.0, 0.0], goal: [500.0, 0.0, 0.0], speed: 40.0}
  - {name: uav4, start: [0.0, -500.0, 1.5707963267948966], goal: [0.0, 500.0, 1.5707963267948966], speed: 40.0}
scenario:
  mode: lockstep
  timeout: 60.0          # simulated seconds
  wall_timeout: 600.0
  startup_timeout: 120.0
  seed: 0
  sim_node: uav_sim
  fleet_plan: false      # straight paths: they all meet at the centre at t = 12.5 s
  traffic: true          # each vehicle's feed /<name>/obstacles holds the other vehicles
  obstacles: {x: [], y: [], vx: [], vy: [], radius: []}   # no intruders
recording:
  enabled: true
  dir: null
  topics: []
  exclude: null
result: null
