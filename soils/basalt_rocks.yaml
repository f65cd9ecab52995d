# The paper's sample 1: big-grained basalt rocks (Leidner, Musić, Wedler, Sec. 4).
name: basalt_rocks
description: Crushed basalt rocks, 8-22 mm, loose and dry, as in the paper's first soil box.
density_kg_m3: 1600
cohesion_pa: 0
adhesion_pa: 0
friction_angle_deg: 40
soil_tool_friction_deg: 26
surcharge_pa: 0
grain_diameter_mm: [8, 22]
gravity: earth
empirical: {c1_n_m2: 232.0, c2_n_m: 12.3}
dem:
  young_pa: 5.0e+7
  poisson: 0.28
  friction_angle_deg: 36.5
  grain_density_kg_m3: 2900
  damping: 0.4
  profile: profiles/basalt_rocks_dem.csv
  ensemble: profiles/basalt_rocks_ensemble
preferred_model: dem
sources:
  - "grain_diameter_mm, empirical: the paper, Sec. 4 and Table 1"
  - "density_kg_m3: gravel / crushed basalt bulk density 1.5-1.7 g/cm³ (typical dry gravel, unverified); mid value"
  - "cohesion_pa, adhesion_pa: dry gravel is cohesionless (Terzaghi, Peck and Mesri, Soil Mechanics in Engineering Practice)"
  - "friction_angle_deg: gravel / crushed basalt φ > 37° (typical for crushed rock, unverified); 40° taken"
  - "soil_tool_friction_deg: δ ≈ 2φ/3 for steel on granular soil (design rule of thumb, assumption)"
  - "dem.young_pa: 5e7 Pa, the softened modulus of a YADE basalt bed measured for this project; real basalt is ~5e10 Pa, softened so that the time step stays practical"
  - "dem.poisson, dem.friction_angle_deg: DEM gravel of the public kckuei/yade-gravels-dem model"
  - "dem.grain_density_kg_m3: basalt grain density 2.9-3.0 g/cm³ (typical for basalt)"
  - "dem.damping: NewtonIntegrator damping 0.2-0.4 (YADE's examples)"
  - "dem.ensemble: eight YADE packings (seeds 1-8) of this file's grains, 60° conical tip, depth from first contact, made for this project (docs/soil.md)"
