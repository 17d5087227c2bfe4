service:
  socket: /run/geoposed/x.sock
  client_queue: 1e12
  max_clients: 5
  gpsd: 127.0.0.1:0
  gpsd_rate_hz: 1e-300
logging: {level: debug}
