width: 160
rig: {type: symmovcam, min_distance_m: 0.5}
placement: {objects_min: 2, objects_max: 4}
noise: {enabled: true}
