// OpenCV plots of the HIL report (hil_plots.hpp).
#include "apace/hil/hil_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace apace::hil {
namespace {

constexpr int kW = 900, kH = 600, kLeft = 80, kRight = 30, kTop = 50, kBottom = 60;
const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kBlue(200, 90, 20), kRed(40, 40, 220), kGreen(40, 160, 40),
    kOrange(0, 140, 255);

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

// A linear axis pair mapping data to pixels, with ticks and labels.
struct Axes {
  double x0, x1, y0, y1;
  int px0 = kLeft, px1 = kW - kRight, py0 = kH - kBottom, py1 = kTop;
  cv::Point map(double x, double y) const {
    return {static_cast<int>(std::lround(px0 + (x - x0) / (x1 - x0) * (px1 - px0))),
            static_cast<int>(std::lround(py0 + (y - y0) / (y1 - y0) * (py1 - py0)))};
  }
  void draw(cv::Mat& img, const std::string& title, const std::string& xl, const std::string& yl) const {
    cv::rectangle(img, {px0, py1}, {px1, py0}, kBlack, 1);
    for (int i = 0; i <= 5; ++i) {
      const double x = x0 + (x1 - x0) * i / 5.0, y = y0 + (y1 - y0) * i / 5.0;
      const cv::Point px = map(x, y0), py = map(x0, y);
      cv::line(img, {px.x, py1}, {px.x, py0}, kGrey, 1);
      cv::line(img, {px0, py.y}, {px1, py.y}, kGrey, 1);
      cv::putText(img, num(x), {px.x - 15, py0 + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
      cv::putText(img, num(y), {5, py.y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
    }
    cv::rectangle(img, {px0, py1}, {px1, py0}, kBlack, 1);
    cv::putText(img, title, {px0, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.65, kBlack, 1, cv::LINE_AA);
    cv::putText(img, xl, {(px0 + px1) / 2 - 40, kH - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlack, 1, cv::LINE_AA);
    cv::putText(img, yl, {5, kTop - 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlack, 1, cv::LINE_AA);
  }
};

void legend(cv::Mat& img, int row, const cv::Scalar& c, const std::string& text) {
  const int x = kW - kRight - 230, y = kTop + 20 + 20 * row;
  cv::line(img, {x, y - 4}, {x + 25, y - 4}, c, 2);
  cv::putText(img, text, {x + 32, y}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
}

Status save(const cv::Mat& img, const std::string& path) {
  try {
    if (!cv::imwrite(path, img)) return make_error(ErrorCode::kIoError, "cannot write " + path);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kIoError, "cannot write " + path + ": " + e.what());
  }
  return {};
}

void polyline(cv::Mat& img, const Axes& ax, const std::vector<Eigen::Vector3d>& pts, const cv::Scalar& c, int w) {
  std::vector<cv::Point> p;
  p.reserve(pts.size());
  for (const auto& v : pts) p.push_back(ax.map(v.x(), v.y()));
  if (p.size() > 1) cv::polylines(img, p, false, c, w, cv::LINE_AA);
}

}  // namespace

Status plot_trajectory_top(const HilReport& r, const std::string& path) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](const Eigen::Vector3d& p) {
    if (!p.allFinite()) return;
    x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  };
  for (const auto* v : {&r.truth_path, &r.estimate_path, &r.setpoint_path})
    for (const auto& p : *v) grow(p);
  if (r.have_goal) grow(r.goal_m);
  if (x0 > x1) x0 = -1, x1 = 1, y0 = -1, y1 = 1;
  // Equal scale on both axes, with a margin.
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const double sx = (x1 - x0) * 1.1 + 1.0, sy = (y1 - y0) * 1.1 + 1.0;
  const double aspect = static_cast<double>(kW - kLeft - kRight) / (kH - kTop - kBottom);
  const double half_x = 0.5 * std::max(sx, sy * aspect), half_y = half_x / aspect;
  Axes ax{cx - half_x, cx + half_x, cy - half_y, cy + half_y};
  ax.draw(img, "top view (ENU): truth, estimate, setpoints", "x [m]", "y [m]");
  polyline(img, ax, r.setpoint_path, kGreen, 1);
  polyline(img, ax, r.truth_path, kBlue, 2);
  polyline(img, ax, r.estimate_path, kRed, 1);
  if (!r.truth_path.empty()) cv::circle(img, ax.map(r.truth_path.front().x(), r.truth_path.front().y()), 6, kBlack, 2);
  if (r.have_goal) cv::drawMarker(img, ax.map(r.goal_m.x(), r.goal_m.y()), kOrange, cv::MARKER_CROSS, 16, 2);
  legend(img, 0, kBlue, "ground truth");
  legend(img, 1, kRed, "estimate (apace-vio)");
  legend(img, 2, kGreen, "setpoints");
  legend(img, 3, kOrange, "goal (cross), start (circle)");
  return save(img, path);
}

Status plot_estimator_error(const HilReport& r, const std::string& path) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  double t1 = 1, e1 = 0.1;
  for (const auto& s : r.errors) t1 = std::max(t1, s.t_s), e1 = std::max(e1, s.error_m);
  Axes ax{0, t1, 0, e1 * 1.1};
  ax.draw(img, "estimator position error |p_est - p_true| (RMSE " + num(r.rmse_m) + " m)", "t [s]", "error [m]");
  std::vector<cv::Point> p;
  for (const auto& s : r.errors) {
    p.push_back(ax.map(s.t_s, s.error_m));
    if (s.lost) cv::circle(img, p.back(), 3, kRed, -1);
  }
  if (p.size() > 1) cv::polylines(img, p, false, kBlue, 2, cv::LINE_AA);
  legend(img, 0, kBlue, "error");
  legend(img, 1, kRed, "lost estimate (dot)");
  return save(img, path);
}

Status plot_histogram(const std::vector<double>& values, double scale, double mark, const std::string& title,
                      const std::string& x_label, const std::string& mark_label, const std::string& path) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  double hi = mark * scale * 1.2;
  for (double v : values) hi = std::max(hi, v * scale * 1.02);
  if (!(hi > 0)) hi = 1;
  constexpr int kBins = 50;
  std::vector<int> bins(kBins, 0);
  for (double v : values) {
    const int b = std::clamp(static_cast<int>(v * scale / hi * kBins), 0, kBins - 1);
    ++bins[static_cast<std::size_t>(b)];
  }
  const int top = std::max(1, *std::max_element(bins.begin(), bins.end()));
  Axes ax{0, hi, 0, top * 1.1};
  ax.draw(img, title + " (n = " + std::to_string(values.size()) + ")", x_label, "count");
  for (int b = 0; b < kBins; ++b) {
    if (bins[static_cast<std::size_t>(b)] == 0) continue;
    cv::rectangle(img, ax.map(hi * b / kBins, 0), ax.map(hi * (b + 1) / kBins, bins[static_cast<std::size_t>(b)]),
                  kBlue, -1);
  }
  const cv::Point m0 = ax.map(mark * scale, 0), m1 = ax.map(mark * scale, top * 1.1);
  cv::line(img, m0, m1, kRed, 2);
  cv::putText(img, mark_label, {m1.x + 5, m1.y + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kRed, 1, cv::LINE_AA);
  return save(img, path);
}

}  // namespace apace::hil
