# The Apollo 14 Active Seismic Experiment: three geophones in a line from the central
# station at about 3, 49 and 94 m (10, 160 and 310 ft; Apollo 14 Preliminary Science Report, NASA SP-272, unverified), with
# thumper shots along the line. Here the thumper line starts at the lander.
name: apollo14-ase
description: Apollo 14 ASE geophone line, deployed by a rover instead of an astronaut.
body: moon
seed: 14
world:
  terrain: {size_m: [110, 20], resolution_m: 0.5, roughness_m: 0.03, craters: 3, rocks: 20}
  soil: lunar_regolith
lander: {position: [0, 0]}
rover: {rack_capacity: 3}
sources:
  - {name: thumper_start, position: [0, 0]}
receivers:
  - {name: G1, from: thumper_start, distance_m: 3.0, bearing_deg: 90}
  - {name: G2, from: thumper_start, distance_m: 49.0, bearing_deg: 90}
  - {name: G3, from: thumper_start, distance_m: 94.0, bearing_deg: 90}
tolerances: {distance_m: 0.10, tilt_deg: 7.0, max_slope_deg: 15}
controller: impedance_ff
end_effector: docking
origin: {lat_deg: -3.6453, lon_deg: -17.4714, elevation_m: 0, body: moon}
# After the deployment the thumper fires at the source and every 5 m along the line (as
# Apollo 16's did, NSSDC); the regolith is the Apollo 14 ASE's own result, the default for
# the Moon (Watkins and Kovach, Science 175, 1244, 1972).
survey: {shot_spacing_m: 5}
