# ROS map_server map exported from hmr-fleet map 'hospital'.
# Named points (service locations and docks, world metres) are in hmr_locations.
image: hospital.pgm
mode: trinary
resolution: 1.0
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
hmr_locations: hospital.locations.json
