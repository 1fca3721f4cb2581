# CONTROL for the closed-loop evaluation (docs/EVALUATION.md): paper_room.yaml with the grey
# grid box re-textured rich, nothing else changed. Not a benchmark scene of its own.
# Reconstruction of the APACE paper's AirSim benchmark: a pile of texture-rich boxes in the
# middle of a textureless room, a grid-textured grey box beside the short way around the
# pile and a small red texture-rich box near the goal. Coordinates and sizes are our own
# (the paper gives none); scenarios/README.md explains every choice.
#
# Top view (x east to the right, y north up), not to scale:
#
#   y=+6 +----------------------------------------------------------------+
#        |                                                                |
#        |                            +--c--+                             |
#        |  S (-9,0)                  | a|b |                    G (9,0)  |
#        |                            +-----+                             |
#        |              [grey]                   (red)                    |
#   y=-6 +----------------------------------------------------------------+
#      x=-12                                                            x=+12
version: 1
name: paper_room_grid_control

# 24 m x 12 m x 4 m room; walls, floor and ceiling are white (no features).
world: {min_m: [-12.0, -6.0, 0.0], max_m: [12.0, 6.0, 4.0], resolution_m: 0.1, walls_texture: none}

# Boxes that touch overlap by 4 cm, so the features on their hidden contact faces are dropped
# ("strictly inside another obstacle"). All boxes stand on the floor or on another box.
obstacles:
  # The pile, blocking the straight start->goal line at x in [-1.3, 1.3], y in [-0.9, 1.9].
  # It is offset towards +y, so the short way around passes on the -y side.
  - {name: pile_base_west, center_m: [-0.64, -0.14, 0.90], size_m: [1.32, 1.52, 1.80], yaw_rad: 0.0, texture: rich}
  - {name: pile_base_east, center_m: [0.64, -0.14, 0.80], size_m: [1.32, 1.52, 1.60], yaw_rad: 0.0, texture: rich}
  - {name: pile_base_north, center_m: [0.00, 1.24, 0.75], size_m: [2.20, 1.32, 1.50], yaw_rad: 0.0, texture: rich}
  - {name: pile_top_tall, center_m: [-0.30, -0.15, 2.51], size_m: [1.40, 1.40, 1.50], yaw_rad: 0.0, texture: rich}
  - {name: pile_top_turned, center_m: [0.20, 1.30, 1.81], size_m: [0.90, 0.90, 0.70], yaw_rad: 0.5, texture: rich}
  # Grey box with a regular grid texture, 1.3 m to the -y side of the straight line, where the
  # shortest way around the pile passes it at about 0.5 m.
  - {name: grey_grid_box, center_m: [-5.00, -1.90, 0.90], size_m: [1.20, 1.20, 1.80], yaw_rad: 0.0, texture: rich}
  # Small red texture-rich box past the pile; the only textured surface within the camera's
  # 5 m depth of the goal, behind and to the right of a vehicle facing the goal.
  - {name: small_red_box, center_m: [5.00, -1.80, 0.30], size_m: [0.60, 0.60, 0.60], yaw_rad: 0.0, texture: rich}

features: {density_per_m2: 20.0, seed: 1}

# 18.0 m apart in a straight line, 3 m from the end walls, at 1.3 m height.
start: {position_m: [-9.0, 0.0, 1.3], yaw_rad: 0.0}
goal: {position_m: [9.0, 0.0, 1.3]}

limits: {v_max_mps: 2.0, a_max_mps2: 2.5, yaw_rate_max_radps: 1.57}

# Intel RealSense D435 as in the paper: 86 x 57 deg.
camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}
