#pragma once
// PAW baseline: perception-aware yaw only (Murali et al., ACC 2019, as the APACE paper
// describes it). The position trajectory is fixed; only the yaw B-spline is optimized, to
// keep landmarks covisible between consecutive camera frames under a smooth field-of-view
// model built from the frustum's half-spaces. No spatial index: every landmark is tested at
// every frame, which is what makes PAW slow (seconds) - by design here too.
//
// Formulation
// -----------
// Yaw spline: the position spline's control-point count N and knot span dt; xi_0..xi_2 are
// fixed by the start yaw, start yaw rate and zero yaw acceleration (as in YawOptimizer); the
// other N - 3 are the variables.
//
// Frames: t_k = k / camera_rate_hz, k = 0 .. M-1, every frame inside [0, (N - 3) dt]
// (M = floor(duration * rate) + 1). At frame k the camera is at p_k = P(t_k) with thrust
// n1_k = thrust_axis(acc(t_k)) (both fixed) and yaw psi_k = sum_i w_i(t_k) xi_{s+i} (cubic
// basis weights of the frame's segment s). Its axes (n1 up, n2 optical/forward, n3 left)
// come from camera_axes(n1_k, psi_k).
//
// Smooth visibility of landmark f at frame k: b = f - p_k, d = |b|, u = b / d,
//   vis = prod_{q=0..4} sigmoid(kappa_plane * m_q . u) * sigmoid(kappa_depth * (max_depth - d))
// with the five frustum half-spaces, all through the camera centre, inward unit normals
//   q = 0 near   : m = n2                                   (in front of the camera)
//   q = 1 left   : m = sin(hfov/2) n2 - cos(hfov/2) n3       (not beyond the left edge)
//   q = 2 right  : m = sin(hfov/2) n2 + cos(hfov/2) n3
//   q = 3 top    : m = sin(vfov/2) n2 - cos(vfov/2) n1
//   q = 4 bottom : m = sin(vfov/2) n2 + cos(vfov/2) n1
// m_q . u is the signed distance of the unit bearing to plane q (the sine of the angle between
// the bearing and the plane), positive inside, so each factor is a smooth step that is 1/2 on
// the plane. The depth factor is a smooth step at max_depth (1/2 there). Defaults: kappa_plane
// = 20 (the factor goes 0.12 -> 0.88 across +-6 deg around a side plane), kappa_depth = 4 /m
// (0.12 -> 0.88 across +-0.5 m). A bearing shorter than 1e-6 m counts as invisible.
// Straight ahead, hfov 86 deg, vfov 57 deg, 2 m away: vis = 0.99985; straight behind: < 1e-8.
//
// Yaw derivative (n1 and p fixed): d vis / d psi = vis * sum_q kappa_plane *
// (1 - sigmoid_q) * (dm_q / d psi) . u, with dm_q / d psi from the camera_axes Jacobians
// (dn2/dpsi, dn3/dpsi; dn1/dpsi = 0). The depth factor does not depend on yaw.
//
// Covisibility: C = sum_{k=0}^{M-2} sum_{all landmarks j} vis(k, j) vis(k+1, j).
// Cost (minimized):
//   w_smooth * sum (third differences of xi)^2 / dt^5        (integral of squared yaw jerk)
// + w_rate * sum_i max(0, |xi_{i+1} - xi_i| / dt - rate_margin * yaw_rate_max)^2
//                                                           (rate control points bound the rate)
// - w_covis * C
// Defaults: w_smooth = 1, w_rate = 100, w_covis = 1, rate_margin = 0.95. The rate penalty is
// soft, and deliberately not stiff at first (a stiff one slows L-BFGS down a lot): if after a
// run a rate control point still exceeds the true limit, the run is repeated from its result
// with w_rate x 10 (penalty continuation), at most rate_restarts = 3 times. So one optimize()
// uses at most budget.max_evaluations x (1 + rate_restarts) evaluations; budget.max_time_s,
// when set, bounds the whole optimize(): the re-runs share it, each getting what is left.
// Gradient: analytic, chained through the frames' basis weights. Solver: NLopt L-BFGS via
// apace::Minimizer with config.budget (default 200 evaluations, no time limit). Initial guess:
// the velocity-direction yaw (velocity_yaw_guide) at the knots, rate-limited, as control
// points. The original method also re-allocates time; here the position trajectory, and so
// its timing, is fixed (the comparison in the APACE paper keeps the position given).
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/core/error.hpp"
#include "apace/optim/minimizer.hpp"
#include "apace/visibility/camera_axes.hpp"

namespace apace {

struct PawFovModel {
  double hfov_rad = 86.0 * M_PI / 180.0;  // RealSense D435
  double vfov_rad = 57.0 * M_PI / 180.0;
  double max_depth_m = 5.0;
  double kappa_plane = 20.0;  // per unit of normalized signed distance
  double kappa_depth = 4.0;   // 1/m
};

// The five inward plane normals of one camera pose and their yaw derivatives
// (order: near, left, right, top, bottom).
struct PawFrustum {
  std::array<Eigen::Vector3d, 5> m;
  std::array<Eigen::Vector3d, 5> dm_dyaw;
};
PawFrustum paw_frustum(const CameraAxes& axes, const CameraAxesJacobians& jac, const PawFovModel& fov) noexcept;

// Smooth visibility of the bearing b = f - p; writes d vis / d yaw when d_dyaw != nullptr.
double paw_visibility(const PawFrustum& frustum, const Eigen::Vector3d& b, const PawFovModel& fov,
                      double* d_dyaw) noexcept;
// The same from a camera position, acceleration and yaw.
double paw_visibility(const Eigen::Vector3d& p, const Eigen::Vector3d& acc_mps2, double yaw_rad,
                      const Eigen::Vector3d& f, const PawFovModel& fov, double* d_dyaw = nullptr) noexcept;

// Velocity-direction yaw at the knot points (N - 2 values): the heading of the velocity where
// its horizontal part is at least min_speed_mps (else the previous value is kept), unwrapped
// from start_yaw and limited to max_step_rad per knot.
std::vector<double> velocity_yaw_guide(const PositionSpline& position, double start_yaw_rad, double max_step_rad,
                                       double min_speed_mps = 0.1);

struct PawYawConfig {
  PawFovModel fov;
  double camera_rate_hz = 20.0;  // frames of the covisibility sum
  double w_smooth = 1.0;
  double w_rate = 100.0;
  double w_covis = 1.0;
  double rate_margin = 0.95;  // rate control points are held below margin * limit
  int rate_restarts = 3;      // re-runs with a 10x w_rate while a rate control point > limit
  MinimizerBudget budget{200, 0.0, 1e-6, 1e-8, 8};
};

struct PawYawProblem {
  const PositionSpline* position = nullptr;  // fixed; must outlive the optimizer's use of it
  std::span<const Eigen::Vector3d> landmarks;
  double start_yaw_rad = 0.0;
  double start_yaw_rate_radps = 0.0;
  double yaw_rate_max_radps = 1.57;
};

struct PawYawResult {
  MinimizeResult minimizer;           // the first run; evaluations/time summed over restarts,
                                      // reason/best_cost of the last run
  double initial_covisibility = 0.0;  // C of the velocity-direction initial guess
  double final_covisibility = 0.0;    // C of the returned spline
  double max_rate_ctrl_radps = 0.0;   // largest |rate control point|: bounds |yaw rate(t)|
  int rate_restarts = 0;              // re-runs with a stiffer rate penalty
  int frames = 0;
  int landmarks = 0;
};

class PawYawOptimizer {
 public:
  Status configure(int max_control_points, const PawYawConfig& config);
  const PawYawConfig& config() const noexcept { return config_; }
  PawYawConfig& mutable_config() noexcept { return config_; }

  // Samples the frames of the problem's position spline and builds the initial guess.
  // Allocates when the frame count or landmark count grows.
  Status set_problem(const PawYawProblem& problem);
  int num_control_points() const noexcept { return n_; }
  int num_frames() const noexcept { return static_cast<int>(frames_.size()); }
  std::span<const double> initial_guess() const noexcept { return {init_.data(), static_cast<size_t>(n_)}; }

  // For the problem of the last set_problem(), over all N control points xi. grad (N values or
  // empty) is overwritten.
  double cost(std::span<const double> xi, std::span<double> grad) noexcept;
  double covisibility(std::span<const double> xi, std::span<double> grad) noexcept;

  // set_problem() + L-BFGS from the initial guess. The result is in *spline.
  Result<PawYawResult> optimize(const PawYawProblem& problem, YawSpline* spline);
  // The clock the time budget is measured on (Minimizer::set_clock).
  void set_clock(const MonotonicClock* clock) noexcept { minimizer_.set_clock(clock); }

 private:
  class FreeObjective;
  struct Frame {
    Eigen::Vector3d p;
    Eigen::Vector3d n1;
    int segment = 0;
    Eigen::Vector4d w;  // basis weights of xi_segment .. xi_segment+3
  };
  PawYawConfig config_;
  int max_ctrl_ = 0;
  int n_ = 0;
  double dt_ = 0.1;
  double rate_limit_ = 0.0;  // margin * yaw_rate_max
  double rate_max_ = 0.0;    // yaw_rate_max
  double w_rate_ = 0.0;      // current rate weight (raised by rate restarts)
  std::span<const Eigen::Vector3d> landmarks_;
  std::vector<Frame> frames_;
  std::vector<double> frame_grad_;           // d C / d psi_k
  std::vector<double> vis_prev_, dvis_prev_, vis_cur_, dvis_cur_;  // per landmark
  std::vector<double> init_;      // initial guess, all control points
  std::vector<double> work_;      // all control points during optimization
  std::vector<double> scratch_;   // term gradients inside cost()
  std::vector<double> grad_all_;  // full gradient for the free-variable objective
  std::vector<double> free_;      // the optimized (non-start) control points
  Minimizer minimizer_;
};

}  // namespace apace
