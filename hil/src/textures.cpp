// Procedural textures of the renderer: a seeded rich tile and a checkerboard, as box-filtered
// power-of-two mip chains (each level the exact 2x2 mean of the one above, so tiles stay
// seamless at every level).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "apace/core/rng.hpp"
#include "apace/hil/renderer.hpp"

namespace apace {
namespace {

Renderer::Texture2D build_mips(const cv::Mat& level0_u8, double texel_m) {
  Renderer::Texture2D tex;
  tex.texel_m = texel_m;
  cv::Mat f;
  level0_u8.convertTo(f, CV_32F, 1.0 / 255.0);
  tex.levels.push_back(f);
  while (tex.levels.back().rows > 1) {
    const cv::Mat& prev = tex.levels.back();
    cv::Mat next(prev.rows / 2, prev.cols / 2, CV_32F);
    for (int y = 0; y < next.rows; ++y) {
      const float* a = prev.ptr<float>(2 * y);
      const float* b = prev.ptr<float>(2 * y + 1);
      float* o = next.ptr<float>(y);
      for (int x = 0; x < next.cols; ++x) o[x] = 0.25f * (a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1]);
    }
    tex.levels.push_back(next);
  }
  return tex;
}

}  // namespace

Renderer::Texture2D make_rich_texture(std::uint64_t seed, int size_px, double texel_m) {
  cv::Mat img(size_px, size_px, CV_8U);
  Rng rng(seed);
  img.setTo(cv::Scalar(static_cast<double>(90 + rng.below(80))));
  // Shapes between 1.5 and 12 cm, high contrast (dark or bright), drawn with wrap-around
  // copies so the tile is seamless.
  const int shapes = size_px * size_px / 300;
  const auto px = [&](double m) { return std::max(1, static_cast<int>(std::lround(m / texel_m))); };
  for (int i = 0; i < shapes; ++i) {
    const int x = static_cast<int>(rng.below(static_cast<std::uint64_t>(size_px)));
    const int y = static_cast<int>(rng.below(static_cast<std::uint64_t>(size_px)));
    const bool dark = rng.uniform01() < 0.5;
    const double v = dark ? rng.uniform(0, 70) : rng.uniform(185, 255);
    const int kind = static_cast<int>(rng.below(3));
    const int r = px(rng.uniform(0.015, 0.06));
    const int w = px(rng.uniform(0.015, 0.12));
    const int h = px(rng.uniform(0.015, 0.12));
    cv::Point tri[3];
    for (auto& p : tri) {
      p = cv::Point(static_cast<int>(rng.uniform(-1.0, 1.0) * r * 2), static_cast<int>(rng.uniform(-1.0, 1.0) * r * 2));
    }
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const cv::Point c(x + dx * size_px, y + dy * size_px);
        if (kind == 0) {
          cv::circle(img, c, r, cv::Scalar(v), cv::FILLED, cv::LINE_AA);
        } else if (kind == 1) {
          cv::rectangle(img, c, c + cv::Point(w, h), cv::Scalar(v), cv::FILLED, cv::LINE_AA);
        } else {
          cv::Point p[3] = {c + tri[0], c + tri[1], c + tri[2]};
          cv::fillConvexPoly(img, p, 3, cv::Scalar(v), cv::LINE_AA);
        }
      }
    }
  }
  return build_mips(img, texel_m);
}

Renderer::Texture2D make_grid_texture(double cell_m, int size_px) {
  // 16 cells across the tile: a cell is size_px / 16 texels.
  const int cell_px = std::max(1, size_px / 16);
  cv::Mat img(size_px, size_px, CV_8U);
  for (int y = 0; y < size_px; ++y) {
    auto* row = img.ptr<unsigned char>(y);
    for (int x = 0; x < size_px; ++x) row[x] = (((x / cell_px) + (y / cell_px)) % 2 == 0) ? 40 : 215;
  }
  return build_mips(img, cell_m / cell_px);
}

}  // namespace apace
