# Four vehicles swapping antipodal points of a 500 m-radius circle at 40 m/s: the straight
# paths all meet at the centre at t = 12.5 s. `ph-plan --fleet config/fleet_swap4.yaml --plot f.png`
kmax: 0.01
safety_radius: 5.0
vehicles:
  - {name: uav1, start: [500, 0, 3.14159265], goal: [-500, 0, 3.14159265], speed: 40}
  - {name: uav2, start: [0, 500, -1.5707963], goal: [0, -500, -1.5707963], speed: 40}
  - {name: uav3, start: [-500, 0, 0], goal: [500, 0, 0], speed: 40}
  - {name: uav4, start: [0, -500, 1.5707963], goal: [0, 500, 1.5707963], speed: 40}
