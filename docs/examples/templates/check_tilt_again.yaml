kind: action_template
name: check_tilt_again
object: geophone
description: Read a deployed geophone's tilt again, after it has had time to settle.
parameters:
  - {name: g, type: geophone}
  - {name: s, type: site}
predicates:
  settled: [site]               # the rover waited beside the geophone released there
  verified: [site]              # its geophone's tilt, read again after settling, is in limits
preconditions: ["deployed(g, s)", "settled(s)", "not verified(s)"]
effects:
  add: ["verified(s)"]
process_model:
  model: action_templates.process.generic:ReadTilt
  parameters: {samples: 400}
postconditions: ["tilt_deg <= tilt_limit_deg"]
on_failure:
  delete: ["deployed(g, s)", "verified(s)", "settled(s)"]
  add: ["tilted(g, s)", "site_free(s)"]
