# Scene options of the main job's small benchmark (scripts/main.sh): 160x120 images, a 3-camera
# FixCam rig close to a small table area, 4-6 objects per scene. Keys as configs/generate/default.yaml.
width: 160
height: 120
view_sets: 1

# The README's main-job figures (2026-12-14) were measured on scenes of the simple placer without
# shadows; these two keys keep the job reproducing them (physics placement and shadows, the
# defaults since, make other scenes).
placement:
  method: simple
  objects_min: 4
  objects_max: 6
  area_x: 0.34
  area_y: 0.34

rig:
  type: fixcam
  distance_m: 0.7
  elevation_deg: 50

light:
  shadows: false
