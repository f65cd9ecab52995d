kind: action_template
name: insert
object: geophone
description: Push the spike to full depth with impedance control and the soil's feed-forward force.
parameters:
  - {name: r, type: rover}
  - {name: g, type: geophone}
  - {name: s, type: site}
preconditions: ["placed(g, s)", "holding(r, g)"]
effects:
  add: ["inserted(g, s)"]
  delete: ["placed(g, s)"]
process_model:
  model: action_templates.process.insert:Insert
  parameters: {controller: impedance_ff, velocity_mm_s: 38.0, depth_tolerance_mm: 3.0, hold_s: 0.5}
postconditions: ["depth_error_mm <= depth_tolerance_mm", "distance_error_95_m <= distance_tolerance_m"]
on_failure:
  delete: ["inserted(g, s)", "localised(r)"]   # a recovery measures the position again
  add: ["blocked(g, s)"]
