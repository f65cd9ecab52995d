kind: action_template
name: imu_realign
object: geophone
description: Hold the geophone over the site, read its IMU and turn the spike to the vertical (along gravity, as a geophone must stand, on a slope too).
parameters:
  - {name: r, type: rover}
  - {name: g, type: geophone}
  - {name: s, type: site}
preconditions: ["holding(r, g)", "at_base(r, s)", "not aligned(g)"]
effects:
  add: ["aligned(g)"]
process_model:
  model: action_templates.process.realign:ImuRealign
  parameters: {hover_m: 0.05, samples: 200, align_tolerance_deg: 0.5}
postconditions: ["misalignment_deg <= align_tolerance_deg"]
