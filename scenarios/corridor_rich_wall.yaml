# A 32 m corridor with one texture-rich wall (north); the other walls, the floor and the
# ceiling are white. The estimator's drift case of docs/EVALUATION.md: the only features are
# on one side, at 1.5 m, for the whole flight.
#
# Top view (x east to the right, y north up), not to scale:
#
#   y=+1.5 +==================== rich wall ========================+
#          |  S (-13,0)                                 G (13,0)   |
#   y=-1.5 +-------------------------------------------------------+
#        x=-16                                                   x=+16
version: 1
name: corridor_rich_wall

world: {min_m: [-16.0, -1.5, 0.0], max_m: [16.0, 1.5, 3.0], resolution_m: 0.1, walls_texture: none}

# The rich wall: a 0.2 m thick box whose inner face is the corridor's north wall (y = 1.4);
# the rest of it is inside the world's wall.
obstacles:
  - {name: rich_wall, center_m: [0.0, 1.5, 1.5], size_m: [32.0, 0.2, 3.0], yaw_rad: 0.0, texture: rich}

features: {density_per_m2: 20.0, seed: 1}

start: {position_m: [-13.0, 0.0, 1.3], yaw_rad: 0.0}
goal: {position_m: [13.0, 0.0, 1.3]}

limits: {v_max_mps: 4.0, a_max_mps2: 2.5, yaw_rate_max_radps: 1.57}

camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}
