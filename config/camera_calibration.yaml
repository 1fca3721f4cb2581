%YAML:1.0
---
# Stereo camera calibration (OpenCV FileStorage; cv::FileStorage reads it, apace loads it
# strictly: every key required unless marked optional, no other key, matrices of the stated
# shape with finite values; errors name the key). The numbers are the simulator's rig
# (hil/README.md "Camera convention", StereoRig): 640x480, 86 x 57 deg field of view,
# fx = 320 / tan(43 deg), fy = 240 / tan(28.5 deg), principal point at the image centre
# (pixel centres at integer coordinates), a rectified pair with the D435's 50 mm baseline.
# vio_source_test checks these numbers against the renderer's.
# Camera frames: OpenCV optical (x right, y down, z forward). Body frame: FLU.
#
# Raw (unrectified) cameras: give the calibration as cv::stereoCalibrate produces it and
# apace-vio rectifies at start-up (cv::stereoRectify, alpha 0; modules/vio/README.md):
#   distortion_model (optional)   plumb_bob (default; radtan and rational_polynomial are the
#                                 same model) or equidistant (fisheye, cv::fisheye)
#   camera_matrix_left/right      per camera [fx 0 cx; 0 fy cy; 0 0 1], principal point
#                                 inside the image; OpenCV's sample names K1 / K2 also work
#   distortion_coefficients_*     1xN or Nx1: plumb_bob k1 k2 p1 p2 [k3 [k4 k5 k6]] (N = 4, 5
#                                 or 8), equidistant k1 k2 k3 k4; or D1 / D2
#   R, T                          any rotation below 30 deg, the right camera mainly along +x
#                                 of the left (T.x < 0, |T.x| largest), baseline 1 mm .. 5 m
#   T_body_left                   the RAW left camera's pose (the rectifying rotation is
#                                 folded in by apace-vio)
# This file has zero distortion, equal camera matrices, R = I, T = (-b, 0, 0): already
# rectified, so no remap runs. config/camera_calibration_raw_example.yaml is a raw example.
image_width: 640
image_height: 480
camera_matrix_left: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [ 343.1579872078984, 0., 319.5, 0., 442.0250126480299, 239.5, 0., 0., 1. ]
distortion_coefficients_left: !!opencv-matrix
  rows: 1
  cols: 5
  dt: d
  data: [ 0., 0., 0., 0., 0. ]
camera_matrix_right: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [ 343.1579872078984, 0., 319.5, 0., 442.0250126480299, 239.5, 0., 0., 1. ]
distortion_coefficients_right: !!opencv-matrix
  rows: 1
  cols: 5
  dt: d
  data: [ 0., 0., 0., 0., 0. ]
# Stereo extrinsic (cv::stereoCalibrate convention): X_right = R X_left + T, metres.
R: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
  rows: 3
  cols: 1
  dt: d
  data: [ -0.05, 0., 0. ]
# Body -> camera extrinsic: the left camera's pose in the body frame (X_body = T_body_left X_left):
# 0.10 m ahead of the body origin, 25 mm to its left; optical z = body +x, x = body -y, y = body -z.
T_body_left: !!opencv-matrix
  rows: 4
  cols: 4
  dt: d
  data: [ 0., 0., 1., 0.10,
          -1., 0., 0., 0.025,
          0., -1., 0., 0.,
          0., 0., 0., 1. ]
