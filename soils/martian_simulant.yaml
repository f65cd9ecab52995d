# The paper's sample 3: small-grained cohesive Martian soil simulant, tested in the lab (1 g).
name: martian_simulant
description: Cohesive Martian soil simulant, grains below 2 mm, in the paper's third soil box on Earth.
density_kg_m3: 1300
cohesion_pa: 100
adhesion_pa: 50
friction_angle_deg: 35
soil_tool_friction_deg: 20
surcharge_pa: 0
grain_diameter_mm: [0.05, 2]
gravity: earth
empirical: {c1_n_m2: 269.9, c2_n_m: 9.7}
dem:
  young_pa: 1.0e+7
  poisson: 0.3
  friction_angle_deg: 35
  grain_density_kg_m3: 2800
  damping: 0.4
preferred_model: feme
sources:
  - "grain_diameter_mm (< 2 mm), empirical, gravity (laboratory on Earth): the paper, Sec. 4 and Table 1"
  - "density_kg_m3: Martian soil bulk densities 1.1-1.5 g/cm³ (Moore et al. 1999); mid value"
  - "cohesion_pa: Viking drift c ≈ 10-100 Pa (Moore et al. 1999); the paper calls the simulant cohesive, so the top of the range (assumption)"
  - "adhesion_pa: c_a = c/2 (assumption, no measured value found)"
  - "friction_angle_deg: Pathfinder cloddy soil φ 34-39° (Moore et al. 1999)"
  - "soil_tool_friction_deg: soil-metal δ ≈ 20° as for JSC-1A (Zeng et al. 2007)"
  - "dem: material for completeness (assumptions); DEM of sub-2 mm grains needs millions of spheres, no trace is shipped"
