# The paper's laboratory: three boxes of soil side by side on Earth (Sec. 4), one geophone
# in each. The boxes are soil regions on a flat floor; the "source" is a hammer-shot point.
name: lab-three-soils
description: The paper's three soil boxes - basalt rocks, clay particles, Martian simulant.
body: earth
seed: 4
world:
  terrain: {size_m: [8, 6], resolution_m: 0.1, roughness_m: 0.002, craters: 0, rocks: 0}
  soil: martian_simulant
  soil_regions:
    - {soil: basalt_rocks, center: [1.0, 0.0], radius_m: 0.4}
    - {soil: clay_particles, center: [2.0, 0.0], radius_m: 0.4}
    - {soil: martian_simulant, center: [3.0, 0.0], radius_m: 0.4}
lander: {position: [0, 0]}
rover: {rack_capacity: 3, odometry_drift: 0.002}
sources:
  - {name: hammer, position: [0, 1.5]}
receivers:
  - {name: basalt_box, code: BAS, position: [1.0, 0.0]}
  - {name: clay_box, code: CLAY, position: [2.0, 0.0]}
  - {name: martian_box, code: MARS, position: [3.0, 0.0]}
tolerances: {distance_m: 0.02, tilt_deg: 7.0, max_slope_deg: 10}
controller: impedance_ff
end_effector: docking
