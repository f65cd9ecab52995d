# Two geophones on a GeoTIFF elevation model instead of a generated terrain (docs/terrain.md):
# synthetic_site_dem.tif, a gentle slope with a bump (invented heights, not a real site) in
# the Moon's equirectangular projection, and its rock map; make_synthetic_dem.py writes both.
# The layout's (0, 0) is the DEM's centre (the default); x is easting, y northing.
name: synthetic-site-dem
description: A two-geophone line on a synthetic DEM with a rock map.
body: moon
seed: 3
world:
  terrain: {dem: synthetic_site_dem.tif, rocks: synthetic_site_rocks.csv}
  soil: lunar_regolith
lander: {position: [-14, -4]}
rover: {rack_capacity: 2}
sources:
  - {name: thumper_start, position: [-14, -4]}
receivers:
  - {name: G1, from: thumper_start, distance_m: 6.0, bearing_deg: 90}
  - {name: G2, from: thumper_start, distance_m: 24.0, bearing_deg: 90}
tolerances: {distance_m: 0.10, tilt_deg: 7.0, max_slope_deg: 15}
controller: impedance_ff
# The map point of (0, 0), easting -529 800 m and northing -110 500 m, in latitude and
# longitude on the IAU 2015 sphere (not read from the DEM: given here). Heights are the
# DEM's own, so the StationXML elevation (elevation_m + z) needs elevation_m 0.
origin: {lat_deg: -3.64406, lon_deg: -17.47168, elevation_m: 0, body: moon}
