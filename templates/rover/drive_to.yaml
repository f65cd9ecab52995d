kind: action_template
name: drive_to
object: rover
description: Drive the rover to a base pose from which the arm reaches the destination.
parameters:
  - {name: r, type: rover}
  - {name: from, type: location}
  - {name: to, type: location}
preconditions: ["at_base(r, from)", "hand_empty(r)"]
effects:
  add: ["at_base(r, to)"]
  delete: ["at_base(r, from)", "localised(r)"]
process_model:
  model: action_templates.process.drive:DriveTo
  parameters: {reach_m: 0.55}
postconditions: ["base_error_m <= 0.05"]
on_failure:
  delete: ["at_base(r, to)"]
  add: ["at_base(r, from)"]
