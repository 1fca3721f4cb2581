# Planner parameters (apace-plan --config, apace-planner). Every key is optional; the values
# here are the built-in defaults. Unknown keys and out-of-range values are errors.
version: 1
deadline_s: 0.25            # whole plan, all stages [1e-4, 3600] (long ones for deterministic replay)

frontend:
  clearance_m: 0.4          # A* keeps voxel centres at least this far from obstacles
  max_expansions: 2000000   # A* node budget
  heuristic_weight: 1.2     # weighted A*: path <= 1.2 x the grid optimum, ~4x fewer expansions
  knot_distance_m: 0.6      # knot span = knot_distance_m / v_max
  cruise_fraction: 0.8      # initial profile speed/acceleration as a fraction of the limits
  max_control_points: 160   # fixed capacity; the knot span grows for longer flights
  max_time_s: 0.1           # A* budget: without a path nothing else can run, so it gets the most

position:                   # stage 1: B-spline optimization (NLopt L-BFGS)
  w_smooth: 1.0             # integral of squared jerk
  w_collision: 100.0        # (clearance - d)^2 below the clearance, per second of flight
  w_feasibility: 50.0       # velocity / acceleration control points beyond margin * limit
  w_time: 5.0               # agility: flight time vs jerk, relative (see modules/README.md); 0 = fixed span
  clearance_m: 0.6
  samples_per_segment: 4
  feasibility_margin: 0.95
  max_reallocations: 3      # knot-span stretches when limits are still broken
  max_collision_boosts: 2   # retries with a 4x stiffer collision term when clearance is broken
  max_clearance_stretches: 2 # then retries 1.3x slower while clearance is still broken
  max_evaluations: 300
  max_time_s: 0.05          # 0 = no time limit (deterministic replay)
  xtol_rel: 1.0e-5
  ftol_rel: 1.0e-7

pag_yaw:                    # PAG baseline yaw: heading towards the position lookahead_s ahead
  lookahead_s: 2.0
  w_smooth: 1.0
  w_guide: 10.0
  w_rate: 10.0
  rate_margin: 0.95
  max_evaluations: 200
  max_time_s: 0.01
  xtol_rel: 1.0e-6
  ftol_rel: 1.0e-8

validation:                 # a trajectory failing these is never returned as ok
  min_clearance_m: 0.3      # ESDF distance along the whole curve
  sample_dt_s: 0.01
  limit_tolerance: 0.02     # relative slack on speed, acceleration and yaw-rate limits

apace:                      # the paper's method (--planner apace)
  w_vc: 4.5                 # lambda_vc: vertical covisibility f_vc (a plan mean over features)
  w_para: 45.0              # lambda_para: parallax f_para (a plan mean)
  a1: 10.0                  # f_vc potential gain [1/rad^2]
  a2: 20.0                  # f_para potential gain [1/rad^2]
  rho_max_deg: 10.0         # acceptable parallax between frames; rho_thr = rate * rho_max * dt
  feature_voxel_m: 0.5      # planning cloud: one feature per voxel
  position_max_evaluations: 150
  max_features_per_pair: 64 # K: features per knot pair, stratified over voxels, weighted
  yaw_samples: 12           # yaw candidates per knot (raised so spacing <= yaw_rate_max * dt)
  w_guide: 0.5              # lambda1: pull to the searched yaw primitives
  w_covisibility: 13.0      # lambda2: covisibility reward (a plan mean)
  search_max_time_s: 0.05
  yaw_w_smooth: 1.0
  yaw_w_rate: 10.0
  yaw_budget: {max_evaluations: 40, max_time_s: 0.03, xtol_rel: 1.0e-6, ftol_rel: 1.0e-8}

paw:                        # PAW baseline (--planner paw): slow by design, own deadline
  deadline_s: 30.0
  w_smooth: 1.0
  w_rate: 100.0
  w_covis: 1.0
  max_evaluations: 200
  max_time_s: 0.0
