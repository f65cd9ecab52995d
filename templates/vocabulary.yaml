kind: vocabulary
description: The types and predicates of seismic-network deployment.
types:
  object: null
  rover: object
  geophone: object
  location: object
  lander: location
  site: location
predicates:
  at_base: [rover, location]     # the rover stands where its arm reaches the location
  in_rack: [geophone, rover]     # the geophone sits in the rover's rack
  hand_empty: [rover]            # the end effector holds nothing
  holding: [rover, geophone]     # the end effector holds the geophone
  aligned: [geophone]            # the held spike is vertical (along gravity), on a slope too
  placed: [geophone, site]       # the spike tip rests on the surface at the site
  inserted: [geophone, site]     # the spike is fully in the soil, still held
  deployed: [geophone, site]     # released, standing within the tilt limit
  site_free: [site]              # no geophone at the site yet
  stored: [geophone, lander]     # the geophone waits at the lander for the rack
  tilted: [geophone, site]       # released, but standing beyond the tilt limit
  blocked: [geophone, site]      # held, its spike stopped short of full depth
  localised: [rover]             # the rover has fused a beacon sighting since it last drove
deployment:
  # The symbolic problem of a network, over r (the rover), l (the lander), s (a receiver's
  # site) and g (a geophone); the planner builds the initial state and each leg's sub-goal
  # from these.
  initial: ["at_base(r, l)", "hand_empty(r)"]
  site: ["site_free(s)"]
  in_rack: ["in_rack(g, r)"]
  stored: ["stored(g, l)"]
  station_goal: ["deployed(g, s)"]
  refill_goal: ["at_base(r, l)", "in_rack(g, r)"]
