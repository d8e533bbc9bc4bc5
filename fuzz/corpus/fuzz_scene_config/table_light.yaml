table: {size_x: 1.2, size_y: 0.8}
light: {min_height_m: 1, max_height_m: 2, radius_m: 0.5}
rig: {type: wigglecam, wiggle_position_m: 0.02}
