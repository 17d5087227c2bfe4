record:
  directory: /var/lib/geoposed/recordings
  start: true
  max_duration_s: 3600
  queue: 64
