kind: action_template
name: localise
object: rover
description: Range and sight the lander's beacon from the mast and fuse it into the rover's position estimate.
parameters:
  - {name: r, type: rover}
  - {name: s, type: location}
preconditions: ["at_base(r, s)", "not localised(r)"]
effects:
  add: ["localised(r)"]
process_model:
  model: action_templates.process.localise:Localise
  parameters: {samples: 20}
postconditions: ["beacon_lost <= 0"]
on_failure:
  delete: ["localised(r)"]
