# A textureless 32 m x 14 m room with a central pile of texture-rich and grid-textured boxes;
# the start is 10.7 m from the pile, beyond the stereo VO's depth range, so the estimator
# starts with nothing to track. The estimator's far-start case of docs/EVALUATION.md.
#
# Top view (x east to the right, y north up), not to scale:
#
#   y=+7 +----------------------------------------------------------------+
#        |                          +--c--+                               |
#        |  S (-12,0)               | a|b |                    G (12,0)   |
#        |                          +-----+                               |
#   y=-7 +----------------------------------------------------------------+
#      x=-16                                                            x=+16
version: 1
name: pile_room_far_start

world: {min_m: [-16.0, -7.0, 0.0], max_m: [16.0, 7.0, 4.0], resolution_m: 0.1, walls_texture: none}

# The pile blocks the straight start->goal line at x in [-1.3, 1.3], y in [-0.9, 1.9]; rich
# and grid faces alternate. Touching boxes overlap by 4 cm.
obstacles:
  - {name: pile_base_west, center_m: [-0.64, -0.14, 0.90], size_m: [1.32, 1.52, 1.80], yaw_rad: 0.0, texture: rich}
  - {name: pile_base_east, center_m: [0.64, -0.14, 0.80], size_m: [1.32, 1.52, 1.60], yaw_rad: 0.0, texture: grid}
  - {name: pile_base_north, center_m: [0.00, 1.24, 0.75], size_m: [2.20, 1.32, 1.50], yaw_rad: 0.0, texture: grid}
  - {name: pile_top_tall, center_m: [-0.30, -0.15, 2.51], size_m: [1.40, 1.40, 1.50], yaw_rad: 0.0, texture: rich}
  - {name: pile_top_turned, center_m: [0.20, 1.30, 1.81], size_m: [0.90, 0.90, 0.70], yaw_rad: 0.5, texture: grid}

features: {density_per_m2: 20.0, seed: 1}

start: {position_m: [-12.0, 0.0, 1.3], yaw_rad: 0.0}
goal: {position_m: [12.0, 0.0, 1.3]}

limits: {v_max_mps: 4.0, a_max_mps2: 2.5, yaw_rate_max_radps: 1.57}

camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}
