# Real-time processes (apace-vio, apace-planner, apace-setpoint, apace-launch --config).
# Strict: unknown keys and out-of-range values are errors naming the key. Relative paths are
# relative to this file's folder. Defaults are the values shown.
version: 1
scenario: ../scenarios/paper_room.yaml   # map + feature cloud (planner), start pose (simulated VIO)
schedule: schedule.yaml                   # optional; no real-time settings without it
log_dir: out/rt                           # histograms at shutdown (relative to the working directory)
status_period_s: 1.0                      # rt/apace/loop_status [0.05, 60]

clock:                                    # where the processes' loops take their time from
  source: monotonic                       # monotonic (flight) | lockstep: stepped by apace-replay --deterministic on
                                          # rt/apace/clock (simulated time, every topic reliable, planner on
                                          # iteration budgets only: bit-identical replays; rt/README.md)
  timeout_s: 30.0                         # [0.1, 3600] lockstep: no clock step or required input this long: exit 1

launch:                                   # apace-launch
  sim: false                              # also start apace-sim (HIL: set vio.source camera_topic)
  # cyphal_bus: unix:/tmp/apace-can       # start `apace-can bus unix:PATH` first (the Unix virtual CAN bus); default none

dds:
  domain_id: 0                            # [0, 230]
  udp_config: cyclonedds.xml              # tests / development (loopback); the vehicle: cyclonedds-deploy.xml
  shm_config: cyclonedds-shm.xml          # used when shared_memory and RouDi runs
  shared_memory: false                    # --shm sets it
  roudi_config: roudi.toml                # apace-launch --shm starts iox-roudi -c this

vio:
  # simulated: SIMULATED odometry (perfect tracking of the last setpoint + noise, no camera);
  # visual odometry (modules/vio StereoVo) on stereo pairs from:
  #   camera_topic: rt/apace/camera/frames (apace-sim, or a camera driver)
  #   directory:    a recorded sequence (vio.directory; layout in rt/README.md)
  #   v4l2:         a V4L2 camera (vio.device), side-by-side pair in one frame
  source: simulated
  rate_hz: 100.0                          # [1, 1000] simulated: odometry rate; visual: frame-source look rate (camera_topic pairs also wake the loop on arrival)
  position_noise_m: 0.0                   # simulated: standard deviation per axis [0, 1]
  velocity_noise_mps: 0.0                 # simulated: [0, 1]
  seed: 1                                 # simulated: noise seed
  calibration: camera_calibration.yaml    # visual: OpenCV calibration (intrinsics, stereo and body extrinsics)
  # directory: recordings/run1            # source directory: required there
  device: /dev/video0                     # source v4l2
  estimator: window                       # visual: window (motion prior + sliding-window bundle adjustment, threaded
                                          # in flight, inline under lock-step) | prior (no back end) | frame_to_map (neither)
  window:                                 # estimator window: the sliding-window bundle adjustment
    keyframes: 8                          # [2, 64] poses in the window
    max_iterations: 8                     # [1, 100] solver iterations per keyframe
    keyframe_interval: 4                  # [1, 100] a measured frame this many frames after the last keyframe is one
    marginalize: false                    # true: the keyframe leaving the window becomes a prior; false: dropped (fixed lag)
  relocalization:                         # estimators window and prior: after a loss, the map from before it is tried again
    max_s: 0.5                            # [0, 5] for this long after the last measured frame; 0: never (the map rebuilt
                                          # at the prediction stays)
    window_landmarks: true                # the window keyframes' landmarks too (tracked from their images), not only the
                                          # last measured frame's
  gyro: true                              # visual: rt/apace/imu's body rates turn the prediction between frames (through a
                                          # loss too); without samples (no IMU, a gap) the constant-rate prediction stays
  imu: off                                # visual, estimator window: on fuses rt/apace/imu's accelerometer and gyroscope
                                          # in the bundle adjustment (preintegrated between keyframes); needs gyro: true
  opencv_threads: 1                       # visual: [0, 64] OpenCV worker threads in apace-vio; 0: OpenCV's default (one per
                                          # core); 1 keeps the front end fast beside the planner on two cores (PERFORMANCE.md)

sim:                                      # apace-sim (simulated vehicle + rendered stereo camera)
  camera_rate_hz: 0.0                     # [0, 120] rendered pairs (and ground truth) per second; 0: the scenario's camera rate
  image_noise_sigma: 2.0                  # [0, 50] grey levels
  disturbance_sigma_mps2: 0.3             # [0, 5] random force on the vehicle
  seed: 1                                 # disturbance and image noise
  texture_seed: 1                         # scene texture
  imu: true                               # a simulated IMU (consumer MEMS noise, seeded) on rt/apace/imu at the vehicle's 500 Hz
  setpoint_input: dds                     # dds: rt/apace/setpoint; cyphal: as the autopilot on setpoint.link.cyphal.interface
                                          # (apace.SetpointNed in, Heartbeat of autopilot_node_id out; needs link.kind cyphal)

planner:
  method: apace                           # apace | paw | pag
  planner_config: planner.yaml            # optional: built-in defaults without it
  replan_period_s: 0.5                    # [0.05, 10]
  expected_latency_s: 0.1                 # a plan starts this far ahead on the current trajectory [0, 1]
  goal_tolerance_m: 0.2                   # at rest this close to the goal: no new plan [0.01, 5]
  max_start_deviation_m: 0.5              # [0.01, 10] odometry further than this from the current trajectory (at the
                                          # odometry's stamp): restart from the trajectory's state shifted by that
                                          # deviation (apace-setpoint rejoins it); must be below setpoint.max_rejoin_distance_m

flight:                                   # flight state machine (apace-planner): idle -> ready -> offboard -> tracking -> hold -> land
  autopilot_link: none                    # none: no link input, the autopilot counts as connected, armed, offboard, airborne;
                                          # autopilot_status: from rt/apace/autopilot/status (apace-setpoint with setpoint.link)
  link_timeout_s: 0.5                     # [0.01, 10] autopilot silent this long: land
  estimator_timeout_s: 0.5                # [0.01, 10] no tracking odometry this long (stale or lost): estimator lost -> hold
  planner_timeout_s: 1.0                  # [0.05, 60] tracking without a new valid trajectory: hold
  estimator_land_after_s: 2.0             # [0, 60] estimator lost this long while airborne: land

setpoint:
  rate_hz: 100.0                          # [1, 1000]
  max_trajectory_age_s: 1.0               # older (header stamp): hold; must exceed planner.replan_period_s
  max_odometry_age_s: 0.2                 # older: hold
  max_jump_m: 0.5                         # [0.001, 10] largest discontinuity stepped over; a trajectory further
                                          # from the setpoints is rejoined (mode rejoining)
  rejoin_speed_mps: 1.0                   # [0.05, 5] closing speed of a rejoin, on top of the trajectory's velocity;
                                          # rejoin_speed_mps / rate_hz must not exceed max_jump_m
  max_rejoin_distance_m: 1.5              # [0.01, 5] a trajectory further than this from the setpoints is not
                                          # rejoined (the straight line is not collision-checked): hold
  hold_deceleration_mps2: 3.0             # [0.2, 20] a hold first brakes a moving setpoint stream this hard (along
                                          # the trajectory it followed when that went stale, else straight on),
                                          # then holds where it stands
  link:                                   # apace-setpoint also hands every setpoint to an autopilot link
    kind: none                            # none | cyphal | px4 (drivers/README.md)
    status_rate_hz: 10.0                  # rt/apace/autopilot/status while a link is on [0.5, 100]
    cyphal:                               # kind: cyphal (Cyphal/CAN v1.0)
      interface: can0                     # SocketCAN interface, or unix:PATH (apace-can bus unix:PATH)
      node_id: 42                         # ours [0, 127]
      autopilot_node_id: 1                # whose uavcan.node.Heartbeat is tracked; != node_id
      subject_id: 1200                    # apace.SetpointNed [0, 8191], not 7509
      mtu: 64                             # 64 (CAN FD) | 8 (classic CAN)
    px4:                                  # kind: px4 (uXRCE-DDS agent topics, PX4 v1.15 messages)
      namespace: ""                       # "" or e.g. px4_1 (topics /px4_1/fmu/...)
      topic_suffix: ""                    # "" for v1.15; newer PX4 releases: e.g. _v1
      offboard_rate_hz: 10.0              # OffboardControlMode [2.5, 100]; PX4 needs > 2 Hz
      status_timeout_s: 1.0               # vehicle_status older: stale; twice as old: lost [0.1, 10]
