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
  # The seismic sensor in the housing, for StationXML: a 10 Hz exploration geophone of the
  # SM-24 class with its 1 kOhm damping shunt (datasheet values: 10 Hz, damping 0.686,
  # 20.9 V/(m/s) shunted), read by a 24-bit digitiser over +-10 V (2^23 / 20 V counts per V).
  sensor_model: 10 Hz geophone (SM-24 class)
  sensor_natural_frequency_hz: 10.0
  sensor_damping_ratio: 0.686
  sensor_sensitivity_v_m_s: 20.9
  sensor_sample_rate_hz: 500.0
  sensor_digitizer_counts_per_v: 419430.4
templates:
  - grasp_geophone.yaml
  - imu_realign.yaml
  - place.yaml
  - insert.yaml
  - release_and_check_tilt.yaml
  - reseat.yaml
  - withdraw.yaml
