kind: object_class
class: geophone
description: A spiked geophone with an IMU in its housing (the paper's dummy).
urdf: ../../worlds/geophone.urdf
properties:
  spike_length_m: 0.090
  spike_diameter_m: 0.008
  tilt_limit_deg: 7.0           # the Apollo ASE requirement the paper quotes; a layout's
                                # tolerances.tilt_deg replaces it
  distance_tolerance_m: 0.10    # as-built source distance change allowed; a layout's
                                # tolerances.distance_m replaces it
  imu_noise_deg: 0.05           # accelerometer tilt noise, one sample (1 sigma)
  imu_bias_deg: 0.2             # fixed tilt bias of the IMU mounting
templates:
  - grasp_geophone.yaml
  - imu_realign.yaml
  - place.yaml
  - insert.yaml
  - release_and_check_tilt.yaml
  - reseat.yaml
  - withdraw.yaml
