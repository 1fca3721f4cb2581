%YAML:1.0
---
# Stereo camera calibration (OpenCV FileStorage; cv::FileStorage reads it, apace loads it
# strictly: every key required, no other key). The numbers are the simulator's rig
# (hil/README.md "Camera convention", StereoRig): 640x480, 86 x 57 deg field of view,
# fx = 320 / tan(43 deg), fy = 240 / tan(28.5 deg), principal point at the image centre
# (pixel centres at integer coordinates), a rectified pair with the D435's 50 mm baseline.
# camera_calibration_test checks these numbers against the renderer's.
# Camera frames: OpenCV optical (x right, y down, z forward). Body frame: FLU.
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
