# Real-time processes on the vehicle (the systemd units of packaging/ use this file): shared
# memory when RouDi runs, the vehicle's real interface (cyclonedds-deploy*.xml), logs under the
# service's working directory. Otherwise as config/rt.yaml (the development/test file).
# Real-time processes (apace-vio, apace-planner, apace-setpoint, apace-launch --config).
# Strict: unknown keys and out-of-range values are errors naming the key. Relative paths are
# relative to this file's folder. Defaults are the values shown.
version: 1
scenario: ../scenarios/paper_room.yaml   # map + feature cloud (planner), start pose (simulated VIO)
schedule: schedule.yaml                   # optional; no real-time settings without it
log_dir: out/rt                           # histograms at shutdown (relative to the working directory)
status_period_s: 1.0                      # rt/apace/loop_status [0.05, 60]

dds:
  domain_id: 0                            # [0, 230]
  udp_config: cyclonedds-deploy-udp.xml   # the vehicle without RouDi (UDP only)
  shm_config: cyclonedds-deploy.xml       # used when shared_memory and RouDi runs
  shared_memory: true                     # falls back to UDP with one warning without RouDi
  roudi_config: roudi.toml                # apace-launch --shm starts iox-roudi -c this

vio:
  source: simulated                       # SIMULATED odometry; on the vehicle: v4l2 (camera) or camera_topic (a camera driver), see rt.yaml
  rate_hz: 100.0                          # [1, 1000]
  position_noise_m: 0.0                   # standard deviation per axis [0, 1]
  velocity_noise_mps: 0.0                 # [0, 1]
  seed: 1

planner:
  method: apace                           # apace | paw | pag
  planner_config: planner.yaml            # optional: built-in defaults without it
  replan_period_s: 0.5                    # [0.05, 10]
  expected_latency_s: 0.1                 # a plan starts this far ahead on the current trajectory [0, 1]
  goal_tolerance_m: 0.2                   # at rest this close to the goal: no new plan [0.01, 5]
  max_start_deviation_m: 0.5              # odometry this far from the trajectory: plan from the odometry (< setpoint.max_rejoin_distance_m)

setpoint:
  rate_hz: 100.0                          # [1, 1000]
  max_trajectory_age_s: 1.0               # older (header stamp): hold; must exceed planner.replan_period_s
  max_odometry_age_s: 0.2                 # older: hold
  max_jump_m: 0.5                         # a larger discontinuity is rejoined at rejoin_speed_mps
  rejoin_speed_mps: 1.0                   # closing speed of a rejoin
  max_rejoin_distance_m: 1.5              # a trajectory further than this from the setpoints: hold
  hold_deceleration_mps2: 3.0             # a hold brakes a moving setpoint stream this hard, then stands
