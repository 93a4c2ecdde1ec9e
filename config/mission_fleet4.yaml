# Four UAVs swap antipodal points of a 500 m-radius circle at 40 m/s (the circle swap): their
# straight paths all meet at the centre at t = 12.5 s. The fleet plan (ph_planner.fleet, the
# same rule as `ph-plan --fleet config/fleet_swap4.yaml`, here with the avoiders' clearance
# margin added) gives three of them a via pose to their right, so that no two safety circles
# (R_s = 5 m) ever meet; each vehicle's planner builds that path. Each avoider also sees the
# other three as traffic (scenario.traffic) and would give way to the right if they came
# closer than planned. One uav_sim simulates the four; each vehicle's planner, avoider and
# tracker run under its namespace (/uav1, ...). Run it with `uav-mission mission_fleet4.yaml`;
# config/mission_fleet4_traffic.yaml flies the same swap without the fleet plan.
# Format: docs/uav_bringup.md (fleet missions). Params files are relative to this file.
name: fleet4_circle_swap
description: Circle swap of four UAVs (paper section 2.1, constraint 2), lockstep over DDS.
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
  fleet_plan: true       # the vehicles' first paths from ph_planner.fleet.plan_fleet
  traffic: true          # each vehicle's feed /<name>/obstacles holds the other vehicles
  obstacles: {x: [], y: [], vx: [], vy: [], radius: []}   # no intruders
recording:
  enabled: true
  dir: null
  topics: []
  exclude: null
result: null
