origin: {latitude_deg: 47.07, longitude_deg: .nan, height_m: 1}
fusion:
  magnetometer: {enabled: false}
