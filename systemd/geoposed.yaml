# geoposed example configuration (/etc/geoposed/geoposed.yaml).
# `geoposed run --config FILE` and `geoposed replay --config FILE` read it; keys are
# validated on load, and an error names the key and its line.

# The publishing side (daemon/service, docs/service.md).
service:
  # geoposed.v1 pose socket (ignored when systemd passes one: geoposed.socket)
  socket: /run/geoposed/geoposed.sock
  socket_mode: "0660"      # octal, as a string
  socket_group: geoposed   # clients in this group may connect
  # gpsd-compatible JSON/NMEA endpoint: HOST:PORT or an absolute socket path; empty:
  # off. Under systemd the endpoint comes from geoposed.socket (FileDescriptorName=gpsd).
  gpsd: ""
  gpsd_rate_hz: 10         # TPV/ATT/NMEA reports per second at most
  client_queue: 512        # frames queued per client before its oldest are dropped (<= 65536)
  max_clients: 256         # pose-socket clients at once (<= 4096)
  max_gpsd_clients: 256    # gpsd-endpoint clients at once, a separate limit (<= 4096)
  idle_timeout_s: 60       # close clients without a subscription / ?WATCH and no request; 0: never
  status_period_s: 1.0
  # State kept across restarts (the magnetometer calibration, mag-calibration.json) when
  # systemd's StateDirectory= ($STATE_DIRECTORY, /var/lib/geoposed) does not say; unset: none.
  # state_directory: /var/lib/geoposed

logging:
  level: info              # trace, debug, info, warn, error

# The pipeline (daemon/pipeline, docs/service.md "Configuration"). Device names below are
# examples: adjust them to the machine. `geoposed replay --config` uses calibration and
# origin only (session.yaml wins where both give a value), `geoposed run` all of it.
devices:
  gnss0: {device: /dev/ttyACM0, baud: 115200}   # or just /dev/ttyACM0 (9600 baud)
  # pps0: {chip: gpiochip0, line: 17, active_low: false}   # PPS for gnss0 (libgpiod)
  imu0: {device: iio:device0, sampling_frequency: 200}     # or {name: bmi160}
  # mag0: {name: ak8975}                                   # a separate IIO magnetometer
  # cam0: {device: /dev/v4l/by-id/usb-CAMERA-video-index0, format: MJPEG, width: 640, height: 480, rate_hz: 30}

# Calibration, inline with session.yaml's (Kalibr's) keys ...
calibration:
  imu0:                                   # continuous-time noise densities (Kalibr names)
    update_rate: 200.0
    gyroscope_noise_density: 1.7e-4       # rad / s / sqrt(Hz)
    gyroscope_random_walk: 2.0e-5         # rad / s^2 / sqrt(Hz)
    accelerometer_noise_density: 2.0e-3   # m / s^2 / sqrt(Hz)
    accelerometer_random_walk: 3.0e-4     # m / s^3 / sqrt(Hz)
  gnss0: {p_imu_antenna: [0.0, 0.0, 0.05]}  # antenna phase centre in the IMU frame [m]
  mag0: {declination_deg: 4.5}              # optional; true = magnetic + declination
  # cam0: {camera_model: pinhole, intrinsics: [fu, fv, pu, pv], distortion_model: radtan,
  #        distortion_coeffs: [k1, k2, p1, p2], resolution: [w, h], T_cam_imu: [4 rows],
  #        timeshift_cam_imu: 0.0}
  # ... or Kalibr's output files instead of cam0 / imu0 (relative to this file):
  # camchain: camchain-imucam.yaml        # its cam0 block
  # imu: imu.yaml                         # imu0: block, or the flat file Kalibr reads

# World frame origin (ENU); without it the first valid GNSS fix sets it.
# origin: {latitude_deg: 47.0707, longitude_deg: 15.4395, height_m: 353.8}

# The estimator's tuning (docs/fusion.md); only the keys given change the defaults.
# The values shown are the defaults.
# fusion:
#   magnetometer: {enabled: true, max_rate_hz: 2, heading_sigma_deg: 5,  # enabled: false
#                  norm_tolerance: 0.08,          # disturbance check before the first fix
#                  inclination_tolerance_deg: 8,  # (afterwards: the World Magnetic Model's field)
#                  field_from_model: true,        # the WMM's field at the first fix as reference
#                  field_prior: false,            # ... also as the hard-iron fit's prior
#                  local_anomaly_uT: 1,           # what the WMM cannot know about the place
#                  local_anomaly_deg: 1}          # (raise them at a known magnetic anomaly)
#   gnss: {error_correlation_s: 40, velocity_sigma_mps: 0.3, use_velocity: true,
#          sigma_scale: 1.3}    # 1 for a receiver whose accuracy was checked on a survey
#   zupt: {enabled: true}
#   init: {assume_forward: false, gsf_max_sigma_deg: 15}
#   history_s: 2

# Recordings while the service runs (docs/recording.md, "While the service runs"):
# `geoposectl record start [--out DIR]` / `geoposectl record stop`. Under the systemd unit
# only the state directory is writable (another place needs ReadWritePaths=, docs/service.md).
# With cam0, this section makes `run` decode the frames so that recordings hold them.
record:
  directory: /var/lib/geoposed/recordings   # where recordings without --out go
  # start: false          # true: a recording starts with the service
  # max_duration_s: 3600  # a recording stops by itself after this long
  # queue: 8192           # samples waiting for the disk before they are dropped (counted)

# SLAM (docs/service.md, "SLAM in the service"): with cam0 configured and calibrated, run
# runs it on its own thread; frames it cannot take in time are dropped (counted in status).
# Its camera poses can go back into the filter (docs/slam.md, "Feedback"). The values shown
# are the defaults.
# slam:
#   enabled: true
#   queue_frames: 8              # frames waiting for SLAM at most (run); more are dropped
#   feedback: false
#   feedback_mode: orientation   # or pose (with the filter's covariance added)
#   feedback_delay_s: 0.5        # applied at frame time + this (below fusion.history_s)
#   feedback_period_s: 1         # at most one pose per period
#   feedback_sigma_deg: 1
