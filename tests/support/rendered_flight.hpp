#pragma once
// A rendered stereo flight for the VO's allocation tests: 8 s past a rich wall, there and back
// at 20 Hz (turns and keyframes all along), some frames blanked (a loss), seeded noise.
#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <vector>

#include <opencv2/core.hpp>

#include "apace/hil/renderer.hpp"
#include "support/render_scenes.hpp"

namespace apace::testing {

struct RenderedPair {
  cv::Mat left, right;
};

inline std::vector<Eigen::Isometry3d> wall_flight_body_poses() {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 160; ++i) {
    const double t = 0.05 * i;
    const double x = -3.0 + 3.0 * std::sin(0.4 * t);
    poses.push_back(body_pose({x, 0.3, 1.4 + 0.1 * std::sin(2.0 * t)}, 0.785 + 0.15 * std::sin(0.9 * t)));
  }
  return poses;
}

// The pairs at the body poses (empty when the renderer cannot be made).
inline std::vector<RenderedPair> render_wall_flight(const std::vector<Eigen::Isometry3d>& body, const std::set<std::size_t>& blank) {
  Scenario s = bare_room({-10, -5, 0}, {10, 5, 4});
  s.obstacles.push_back(box({0.0, 3.0, 1.5}, {16.0, 0.4, 3.0}, Texture::kRich));
  const PinholeCamera cam = PinholeCamera::from_spec(s.camera);
  const StereoRig rig;
  auto renderer = Renderer::create(s, cam, RenderConfig{});
  std::vector<RenderedPair> pairs;
  if (!renderer) return pairs;
  Rng noise(11);
  for (std::size_t i = 0; i < body.size(); ++i) {
    RenderedPair p;
    if (!renderer->render(body[i] * rig.T_body_left(), &noise, &p.left, nullptr) ||
        !renderer->render(body[i] * rig.T_body_right(), &noise, &p.right, nullptr)) {
      return {};
    }
    if (blank.count(i)) p.left.setTo(cv::Scalar(128)), p.right.setTo(cv::Scalar(128));
    pairs.push_back(p);
  }
  return pairs;
}

}  // namespace apace::testing
