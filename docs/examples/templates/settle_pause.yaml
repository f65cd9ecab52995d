kind: action_template
name: settle_pause
object: geophone
description: Wait beside a released geophone, arm still, so that it settles in the soil.
parameters:
  - {name: r, type: rover}
  - {name: g, type: geophone}
  - {name: s, type: site}
predicates:
  settled: [site]               # the rover waited beside the geophone released there
preconditions: ["deployed(g, s)", "at_base(r, s)", "hand_empty(r)"]
effects:
  add: ["settled(s)"]
process_model:
  model: action_templates.process.generic:HoldStill
  parameters: {duration_s: 2.0}
postconditions: ["held_s >= duration_s", "drift_mm <= 1.0"]
