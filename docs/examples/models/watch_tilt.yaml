kind: action_template
name: watch_tilt
object: geophone
description: Watch a released geophone's tilt for a while; it must hold within 0.5 degrees.
parameters:
  - {name: r, type: rover}
  - {name: g, type: geophone}
  - {name: s, type: site}
predicates:
  watched: [site]               # the tilt of the geophone released there was watched
preconditions: ["deployed(g, s)", "at_base(r, s)", "hand_empty(r)", "not watched(s)"]
effects:
  add: ["watched(s)"]
process_model:
  model: tilt_watch:TiltWatch   # docs/examples/models/tilt_watch.py, with --models
  parameters: {duration_s: 2.0, samples: 200}
postconditions: ["tilt_change_deg <= 0.5"]
