kind: action_template
name: place
object: geophone
description: Lower the aligned geophone until the spike tip rests on the surface at the site.
parameters:
  - {name: r, type: rover}
  - {name: g, type: geophone}
  - {name: s, type: site}
preconditions: ["holding(r, g)", "aligned(g)", "at_base(r, s)", "site_free(s)", "localised(r)"]
effects:
  add: ["placed(g, s)"]
  delete: ["site_free(s)"]
process_model:
  model: action_templates.process.place:Place
  parameters: {speed_m_s: 0.02, site_tolerance_mm: 10.0}
postconditions: ["site_error_mm <= site_tolerance_mm", "tip_height_mm <= 5.0"]
on_failure:
  delete: ["placed(g, s)"]
  add: ["site_free(s)"]
