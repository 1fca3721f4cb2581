# rt-hil.yaml with the IMU fused in apace-vio's back end (vio.imu: on): apace-hil sim
# --config config/rt-hil-imu.yaml. Every key as in rt.yaml (which documents them); only what
# differs from its defaults is set here.
version: 1
scenario: ../scenarios/paper_room.yaml
schedule: schedule.yaml
log_dir: out/rt-hil

launch:
  sim: true

dds:
  domain_id: 0
  udp_config: cyclonedds.xml
  shm_config: cyclonedds-shm.xml
  shared_memory: false                    # --shm: the 600 KiB camera pairs then go zero-copy

vio:
  source: camera_topic
  rate_hz: 200.0                          # frame-source look rate; camera_topic pairs also wake the loop on arrival
  calibration: camera_calibration.yaml
  imu: on                                 # apace-sim's accelerometer and gyroscope, preintegrated between keyframes

sim:
  camera_rate_hz: 0.0                     # the scenario's (20 Hz for the paper room)

planner:
  method: apace
  planner_config: planner.yaml
  # apace-sim flies from its own true state (like motion capture), not from the VO: a VO error
  # never shows as the vehicle being off its trajectory, only as odometry off the trajectory.
  # Here the deviation measures the VO error (0.5-4.3 m in the paper room at 2 m/s, hil/README.md),
  # and a restart from the odometry moves the vehicle by that error at every replan (the
  # rejoin flies it) without ever reducing it. Above the VO errors seen.
  max_start_deviation_m: 4.5

setpoint:
  max_rejoin_distance_m: 5.0              # above planner.max_start_deviation_m (checked at load)
