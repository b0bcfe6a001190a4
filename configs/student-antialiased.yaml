# The shipped recipe (configs/student.yaml) on the anti-aliased raster: the map's drivable area, centrelines and route
# drawn with sub-pixel precision, so that an offset of the ego from its lane's centre below one pixel (0.75 m) shows.
# Train: simbench train student -c configs/student-antialiased.yaml
extends: student.yaml
output: runs/student-antialiased.safetensors
run_dir: runs/student-antialiased
bev:
  antialiased: true
