%YAML:1.0
---
# Example calibration of a RAW stereo rig (distorted, slightly different intrinsics, cameras
# not parallel): the content cv::stereoCalibrate gives, plus the body extrinsic. The numbers
# are illustrative (a 640x480 pair with a wide-angle lens, 60 mm baseline), not a real
# device's; stereo_rectification_test loads and rectifies this file. Same keys and strict
# rules as config/camera_calibration.yaml (see its comments); apace-vio rectifies such a rig
# at start-up (modules/vio StereoRectifier) and runs the VO on the rectified pair.
image_width: 640
image_height: 480
# plumb_bob (= radtan): k1 k2 p1 p2 [k3 [k4 k5 k6]], 4, 5 or 8 coefficients; or equidistant
# (cv::fisheye): k1 k2 k3 k4.
distortion_model: plumb_bob
camera_matrix_left: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [ 421.3, 0., 322.4, 0., 419.8, 243.1, 0., 0., 1. ]
distortion_coefficients_left: !!opencv-matrix
  rows: 1
  cols: 5
  dt: d
  data: [ -0.281, 0.0893, 0.00081, -0.00052, -0.0121 ]
camera_matrix_right: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [ 424.0, 0., 316.9, 0., 422.2, 238.2, 0., 0., 1. ]
distortion_coefficients_right: !!opencv-matrix
  rows: 1
  cols: 5
  dt: d
  data: [ -0.274, 0.0851, -0.00063, 0.00041, -0.0109 ]
# Stereo extrinsic (cv::stereoCalibrate convention): X_right = R X_left + T, metres.
# R: about 1.3 deg (rotation vector 0.012, -0.019, 0.006 rad).
R: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [ 0.9998015089, -0.0061134539, -0.0189622885,
          0.0058854642, 0.9999100041, -0.0120559155,
          0.0190342853, 0.0119419206, 0.9997475114 ]
T: !!opencv-matrix
  rows: 3
  cols: 1
  dt: d
  data: [ -0.0600, 0.0009, -0.0004 ]
# Body -> camera extrinsic of the RAW left camera (X_body = T_body_left X_left); the
# rectifying rotation is folded in by apace-vio.
T_body_left: !!opencv-matrix
  rows: 4
  cols: 4
  dt: d
  data: [ 0., 0., 1., 0.10,
          -1., 0., 0., 0.03,
          0., -1., 0., 0.,
          0., 0., 0., 1. ]
