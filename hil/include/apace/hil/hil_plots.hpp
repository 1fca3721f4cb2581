#pragma once
// The HIL report's PNG plots, drawn with OpenCV (no Python at run time): a top view of the
// truth, the estimate and the setpoints; the estimator error over time (lost estimates
// marked); histograms of plan times (deadline marked) and setpoint intervals (nominal period
// marked).
#include <string>

#include "apace/core/error.hpp"
#include "apace/hil/hil_report.hpp"

namespace apace::hil {

Status plot_trajectory_top(const HilReport& r, const std::string& path);
Status plot_estimator_error(const HilReport& r, const std::string& path);
// A histogram of `values` scaled by `scale` (e.g. 1e3 for ms) with a vertical marker at `mark`.
Status plot_histogram(const std::vector<double>& values, double scale, double mark, const std::string& title,
                      const std::string& x_label, const std::string& mark_label, const std::string& path);

}  // namespace apace::hil
