# Scene options of the ablation benchmark (scripts/ablations.sh), built for the paper's questions.
# Keys as configs/generate/default.yaml; the objects come from the script (--objects).
# - Physics clutter of 7-9 objects on a small area, seen from a low rig: objects lean on and hide
#   behind each other, so some are hidden in view 0 and visible in the others (question b).
# - The main job's image size and rig distance, so one training step costs what it does there.
width: 160
height: 120
view_sets: 1

placement:
  method: physics
  objects_min: 7
  objects_max: 9
  area_x: 0.3
  area_y: 0.3

rig:
  type: fixcam
  distance_m: 0.7
  elevation_deg: 35
