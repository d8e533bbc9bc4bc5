placement: {objects_min: 9, objects_max: 3}
rig: {elevation_deg: -30}
