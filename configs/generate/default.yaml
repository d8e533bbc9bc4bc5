# symfm6d_generate scene options (symfm6d::render::SceneOptions). Every key is optional; command
# line flags (--width, --height, --rig, --objects-min, --objects-max, --view-sets, --depth-noise)
# override the file. Units: metres, degrees, pixels. World frame: z up, table top z = 0 centred
# at the origin.
width: 640                # image size; intrinsics are YCB-Video's K1 scaled to it
height: 480
fx: 0                     # intrinsics in pixels; all 0: YCB-Video's K1 scaled to width x height
fy: 0                     # (MV-YCB output: 497.7778, 497.7778, 320, 240 at 640x480)
cx: 0
cy: 0
view_sets: 1              # rig poses per object placement (views per scene = sets x cameras)
visib_delta_m: 0.005      # BOP visibility tolerance (bop19 rule; 5 mm as for PBR data)
silhouette_margin: -1     # canvas pixels past each border for px_count_all/bbox_obj (-1: image size)

table:
  size_x: 1.2             # table top extent
  size_y: 1.2
  thickness: 0.04
  texture_tile_m: 0.4     # texture repeat

placement:
  method: physics         # physics: Bullet drop in clutter (stacking, leaning, occlusions);
                          # simple: stable bbox face, random yaw and xy, no overlap (microseconds)
  objects_min: 8          # physics: fewer left on the table -> the scene is retried
  objects_max: 16
  area_x: 0.6             # placement area on the table, centred (physics: the temporary walls)
  area_y: 0.6
  gap_m: 0.004            # simple: minimal gap between footprints
  upright_probability: 0.6  # simple: else one of the six bbox faces, weight footprint area / height
  distinct: true          # each object at most once while the catalogue suffices
  attempts_per_object: 200  # simple: draws per object
  scene_attempts: 8       # whole-scene retries (new sub-seed) before "impossible placement"
  physics:                # method physics (Bullet, single-threaded per scene, deterministic)
    rate_hz: 240          # simulation steps per second
    walls_s: 1.0          # at most this long with temporary walls around the area ...
    release_s: 1.5        # ... then at most this long without them; not at rest by then: retry
    settle_linear_mps: 0.02   # at rest: every object moved slower than this on average over 0.1 s
    settle_angular_rps: 0.2   # and turned slower than this
    friction: 0.6
    rolling_friction: 0.01    # stops cans rolling forever
    restitution: 0.1
    linear_damping: 0.1
    angular_damping: 0.4
    drop_gap_m: 0.01      # vertical gap between the bounding spheres of objects dropped above each other
    hull_margin_m: 0.001  # Bullet's collision margin of convex-hull shapes

rig:
  type: fixcam            # fixcam | wigglecam | symmovcam
  distance_m: 0.9         # fixcam / wigglecam: distance to the table centre
  elevation_deg: 40       # above the table plane
  azimuth0_deg: -90       # camera 0; the others at +120 and +240 degrees
  wiggle_position_m: 0.03 # wigglecam: true pose jitter per axis (annotated pose = nominal)
  wiggle_rotation_deg: 3.0
  min_distance_m: 0.7     # symmovcam: one camera per azimuth quadrant, new every scene
  max_distance_m: 1.1
  min_elevation_deg: 25
  max_elevation_deg: 65
  target_jitter_m: 0.05   # look-at point within +-this of the table centre
  min_height_m: 0.05      # a camera lower than this above the table top is an error

noise:                    # Kinect-like depth noise on the written depth (and visibility)
  enabled: false
  sigma_per_m2: 0.0015    # sigma = 1.5 mm * (z / 1 m)^2
  edge_jump_m: 0.02       # a depth jump larger than this to a 4-neighbour is an edge
  edge_dropout: 0.5       # probability an edge pixel loses its depth

light:                    # one point light per scene
  min_height_m: 0.8
  max_height_m: 1.8
  radius_m: 0.8           # xy within this radius of the table centre
  shadows: true           # objects cast shadows on the table and each other (a shadow map per scene)
  shadow_map_size: 512    # shadow map texels per side (aimed at the objects: ~1-2 mm a texel)
  shadow_bias_m: 0.003    # depth tolerance of the shadow test

objects:                  # which objects scenes are made of (--extras, --objects, --scans override)
  extras: false           # also the extra symmetric objects 22-24
  ids: []                 # object ids to use, e.g. [2, 13, 19, 25]; empty: all of the set
  scans: ""               # folder of scanned meshes (bash scripts/fetch_scans.sh: data/scans), each
                          # a non-symmetric object 25, 26, ... in file-name order; relative to the
                          # working directory; "": none
  scan_size_cm: 12        # longest side of each scan, 5-20 cm
