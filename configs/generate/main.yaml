# Scene options of the main job's small benchmark (scripts/main.sh): 160x120 images, a 3-camera
# FixCam rig close to a small table area, 4-6 objects per scene. Keys as configs/generate/default.yaml.
width: 160
height: 120
view_sets: 1

placement:
  objects_min: 4
  objects_max: 6
  area_x: 0.34
  area_y: 0.34

rig:
  type: fixcam
  distance_m: 0.7
  elevation_deg: 50
