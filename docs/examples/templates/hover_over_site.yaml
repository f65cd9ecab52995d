kind: action_template
name: hover_over_site
object: rover
description: Hold the empty docking face 15 cm above a free site, flange down.
parameters:
  - {name: r, type: rover}
  - {name: s, type: site}
predicates:
  hovered: [site]               # the arm's empty face was held above the site
preconditions: ["at_base(r, s)", "hand_empty(r)", "site_free(s)"]
effects:
  add: ["hovered(s)"]
process_model:
  model: action_templates.process.generic:MoveToolRelative
  parameters: {dx_m: 0.0, dy_m: 0.0, dz_m: 0.15, approach_m: 0.05, speed_m_s: 0.05, tool: face}
postconditions: ["position_error_mm <= 2.0"]
on_failure:
  delete: ["hovered(s)"]
