# Eight UAVs swap antipodal points of a 500 m-radius circle at 40 m/s: the circle swap of
# config/mission_fleet4.yaml with eight vehicles (all eight straight paths meet at the centre
# at t = 12.5 s). Fleet plan + traffic as there; the simulator alone and one process per
# vehicle (25 nodes in 9 processes). Run it with `uav-mission mission_fleet8.yaml`.
# Format: docs/uav_bringup.md (fleet missions).
name: fleet8_circle_swap
description: Circle swap of eight UAVs (paper section 2.1, constraint 2), lockstep over DDS.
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
  - {name: uav1, start: [500.000000, 0.000000, 3.141592653590], goal: [-500.000000, -0.000000, 3.141592653590], speed: 40.0}
  - {name: uav2, start: [353.553391, 353.553391, -2.356194490192], goal: [-353.553391, -353.553391, -2.356194490192], speed: 40.0}
  - {name: uav3, start: [0.000000, 500.000000, -1.570796326795], goal: [-0.000000, -500.000000, -1.570796326795], speed: 40.0}
  - {name: uav4, start: [-353.553391, 353.553391, -0.785398163397], goal: [353.553391, -353.553391, -0.785398163397], speed: 40.0}
  - {name: uav5, start: [-500.000000, 0.000000, 0.000000000000], goal: [500.000000, -0.000000, 0.000000000000], speed: 40.0}
  - {name: uav6, start: [-353.553391, -353.553391, 0.785398163397], goal: [353.553391, 353.553391, 0.785398163397], speed: 40.0}
  - {name: uav7, start: [-0.000000, -500.000000, 1.570796326795], goal: [0.000000, 500.000000, 1.570796326795], speed: 40.0}
  - {name: uav8, start: [353.553391, -353.553391, 2.356194490192], goal: [-353.553391, 353.553391, 2.356194490192], speed: 40.0}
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
process: per_vehicle
