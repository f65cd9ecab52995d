kind: object_class
class: rover
description: A mobile manipulator - a rover base with a 7-DoF arm and a geophone rack.
templates: [drive_to.yaml, localise.yaml, refill_rack.yaml]
