// Per-pixel ray casting renderer (see renderer.hpp).
#include "apace/hil/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace apace {
namespace {

constexpr int kRichTilePx = 512;
constexpr double kRichTexelM = 0.005;
constexpr int kGridTilePx = 512;

// Bilinear sample of one mip level with wrap-around (power-of-two sizes).
inline float sample_level(const cv::Mat& lvl, float x, float y) noexcept {
  const int n = lvl.cols;
  const int mask = n - 1;
  // Texture coordinates are >= -0.5 (surface coordinates are non-negative): floor by
  // truncation after a shift.
  const int ix = static_cast<int>(x + 1.0f) - 1;
  const int iy = static_cast<int>(y + 1.0f) - 1;
  const float ax = x - static_cast<float>(ix);
  const float ay = y - static_cast<float>(iy);
  const int x0 = ix & mask;
  const int y0 = iy & mask;
  const int x1 = (x0 + 1) & mask;
  const int y1 = (y0 + 1) & mask;
  const float* r0 = lvl.ptr<float>(y0);
  const float* r1 = lvl.ptr<float>(y1);
  const float top = r0[x0] + ax * (r0[x1] - r0[x0]);
  const float bot = r1[x0] + ax * (r1[x1] - r1[x0]);
  return top + ay * (bot - top);
}

// log2 to about 0.01 (level of detail only): exponent bits plus a quadratic in the mantissa.
inline float fast_log2(float x) noexcept {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 255u) - 127);
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, sizeof m);
  const float f = m - 1.0f;
  return e + f * (1.3465f - 0.3465f * f);
}

// Trilinear sample at surface coordinates (s, t) metres with a pixel footprint fp metres.
inline float sample_texture(const Renderer::Texture2D& tex, float s, float t, float fp) noexcept {
  const float texel = static_cast<float>(tex.texel_m);
  const int last = static_cast<int>(tex.levels.size()) - 1;
  float level = fast_log2(std::max(fp / texel, 1e-6f));
  if (level <= 0.0f) return sample_level(tex.levels[0], s / texel - 0.5f, t / texel - 0.5f);
  if (level >= static_cast<float>(last)) return tex.levels[last].at<float>(0, 0);
  const int l0 = static_cast<int>(level);
  const float a = level - static_cast<float>(l0);
  const float sc0 = texel * static_cast<float>(1 << l0);
  const float sc1 = 2.0f * sc0;
  const float v0 = sample_level(tex.levels[l0], s / sc0 - 0.5f, t / sc0 - 0.5f);
  const float v1 = sample_level(tex.levels[l0 + 1], s / sc1 - 0.5f, t / sc1 - 0.5f);
  return v0 + a * (v1 - v0);
}

float face_shade(const Eigen::Vector3f& normal) {
  const Eigen::Vector3f light = Eigen::Vector3f(0.4f, 0.25f, 0.88f).normalized();
  return 0.7f + 0.25f * normal.dot(light);
}

int texture_index(Texture t) { return t == Texture::kRich ? 1 : (t == Texture::kGrid ? 2 : 0); }

// Per-frame ray setup of one box: origin and the linear map (u, v) -> direction, box frame.
struct BoxRays {
  Eigen::Vector3f o, a, b, c;  // d(u, v) = a u + b v + c
  int u0, u1, v0, v1;          // screen rectangle that may see the box (inclusive)
  float zmin;                  // smallest z-depth of its corners (0 when one is behind): a bound on its hits
  int id;
};

}  // namespace

PinholeCamera PinholeCamera::from_spec(const CameraSpec& spec) noexcept {
  PinholeCamera cam;
  cam.width_px = spec.width_px;
  cam.height_px = spec.height_px;
  const double deg = 3.14159265358979323846 / 180.0;
  cam.fx = 0.5 * spec.width_px / std::tan(0.5 * spec.hfov_deg * deg);
  cam.fy = 0.5 * spec.height_px / std::tan(0.5 * spec.vfov_deg * deg);
  cam.cx = 0.5 * (spec.width_px - 1);
  cam.cy = 0.5 * (spec.height_px - 1);
  return cam;
}

Eigen::Matrix3d StereoRig::R_body_optical() noexcept {
  Eigen::Matrix3d r;
  // columns: optical x (right) = body -y, optical y (down) = body -z, optical z = body +x
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return r;
}

Eigen::Isometry3d StereoRig::T_body_left() const noexcept {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = R_body_optical();
  t.translation() = Eigen::Vector3d(forward_m, 0.5 * baseline_m, 0.0);
  return t;
}

Eigen::Isometry3d StereoRig::T_body_right() const noexcept {
  Eigen::Isometry3d t = T_body_left();
  t.translation() += R_body_optical() * Eigen::Vector3d(baseline_m, 0.0, 0.0);
  return t;
}

Result<Renderer> Renderer::create(const Scenario& scenario, const PinholeCamera& camera, const RenderConfig& config) {
  if (camera.width_px < 8 || camera.height_px < 8 || camera.width_px > 8192 || camera.height_px > 8192) {
    return make_error(ErrorCode::kInvalidArgument, "renderer: image size must be in [8, 8192] pixels");
  }
  if (!(camera.fx > 0) || !(camera.fy > 0) || !std::isfinite(camera.cx) || !std::isfinite(camera.cy)) {
    return make_error(ErrorCode::kInvalidArgument, "renderer: focal lengths must be positive and finite");
  }
  if (!(config.noise_sigma >= 0) || !(config.exposure > 0) || !(config.grid_cell_m > 0) ||
      !(config.none_albedo >= 0 && config.none_albedo <= 1) || !(config.near_m > 0)) {
    return make_error(ErrorCode::kInvalidArgument, "renderer: noise_sigma >= 0, exposure > 0, grid_cell_m > 0, "
                                                   "none_albedo in [0, 1] and near_m > 0 are required");
  }
  Renderer r;
  r.camera_ = camera;
  r.config_ = config;
  r.rich_ = make_rich_texture(config.texture_seed, kRichTilePx, kRichTexelM);
  r.grid_ = make_grid_texture(config.grid_cell_m, kGridTilePx);
  Rng offsets(config.texture_seed ^ 0x9e3779b97f4a7c15ULL);
  const auto fill_faces = [&](Box& b, bool inward) {
    for (int f = 0; f < 6; ++f) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[f / 2] = (f % 2 == 1) ? 1.0f : -1.0f;
      n = b.r_wb * n;
      if (inward) n = -n;
      b.shade[f] = face_shade(n);
      b.offset[f] = Eigen::Vector2f(static_cast<float>(offsets.uniform(0, 10)), static_cast<float>(offsets.uniform(0, 10)));
    }
  };
  r.room_min_ = scenario.world_min_m.cast<float>();
  r.room_max_ = scenario.world_max_m.cast<float>();
  r.room_.r_wb.setIdentity();
  r.room_.center = 0.5f * (r.room_min_ + r.room_max_);
  r.room_.half = 0.5f * (r.room_max_ - r.room_min_);
  r.room_.texture = texture_index(scenario.walls_texture);
  fill_faces(r.room_, true);
  for (const BoxObstacle& ob : scenario.obstacles) {
    Box b;
    const float c = static_cast<float>(std::cos(ob.yaw_rad));
    const float s = static_cast<float>(std::sin(ob.yaw_rad));
    b.r_wb << c, -s, 0, s, c, 0, 0, 0, 1;
    b.center = ob.center_m.cast<float>();
    b.half = 0.5f * ob.size_m.cast<float>();
    b.texture = texture_index(ob.texture);
    fill_faces(b, false);
    r.boxes_.push_back(b);
  }
  return r;
}

Status Renderer::render(const Eigen::Isometry3d& T_world_cam, Rng* noise, cv::Mat* gray, cv::Mat* depth) const {
  if (gray == nullptr) return make_error(ErrorCode::kInvalidArgument, "renderer: no output image");
  if (!T_world_cam.matrix().allFinite()) return make_error(ErrorCode::kInvalidArgument, "renderer: non-finite camera pose");
  const Eigen::Vector3f o = T_world_cam.translation().cast<float>();
  if ((o.array() <= room_min_.array()).any() || (o.array() >= room_max_.array()).any()) {
    return make_error(ErrorCode::kInvalidArgument, "renderer: camera outside the room");
  }
  const int W = camera_.width_px;
  const int H = camera_.height_px;
  gray->create(H, W, CV_8UC1);
  if (depth) depth->create(H, W, CV_32FC1);

  const Eigen::Matrix3f R = T_world_cam.linear().cast<float>();
  const float fx = static_cast<float>(camera_.fx), fy = static_cast<float>(camera_.fy);
  const float cx = static_cast<float>(camera_.cx), cy = static_cast<float>(camera_.cy);
  const Eigen::Vector3f A = R.col(0) / fx;
  const Eigen::Vector3f B = R.col(1) / fy;
  const Eigen::Vector3f C = R.col(2) - cx * A - cy * B;
  const float fmin = std::min(fx, fy);
  const float near = static_cast<float>(config_.near_m);

  // Boxes: rays in the box frame, and the screen rectangle of the projected corners (the
  // whole image when a corner lies behind the camera and another in front; skipped when all
  // corners are behind).
  std::vector<BoxRays> rays;
  rays.reserve(boxes_.size());
  const Eigen::Matrix3f Rt = R.transpose();
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const Box& b = boxes_[i];
    BoxRays br;
    const Eigen::Matrix3f rbt = b.r_wb.transpose();
    br.o = rbt * (o - b.center);
    br.a = rbt * A;
    br.b = rbt * B;
    br.c = rbt * C;
    int behind = 0;
    br.zmin = std::numeric_limits<float>::infinity();
    br.id = static_cast<int>(i);
    float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f corner(k & 1 ? b.half.x() : -b.half.x(), k & 2 ? b.half.y() : -b.half.y(),
                                   k & 4 ? b.half.z() : -b.half.z());
      const Eigen::Vector3f pc = Rt * (b.r_wb * corner + b.center - o);
      br.zmin = std::min(br.zmin, std::max(pc.z(), 0.0f));
      if (pc.z() <= near) {
        ++behind;
        continue;
      }
      const float u = fx * pc.x() / pc.z() + cx, v = fy * pc.y() / pc.z() + cy;
      umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    }
    if (behind == 8) continue;
    if (behind > 0) {
      br.u0 = 0, br.u1 = W - 1, br.v0 = 0, br.v1 = H - 1;
    } else {
      br.u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
      br.u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)) + 1);
      br.v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
      br.v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)) + 1);
      if (br.u0 > br.u1 || br.v0 > br.v1) continue;
    }
    rays.push_back(br);
  }
  // Front to back: a pixel stops testing boxes once the next one cannot be nearer.
  std::sort(rays.begin(), rays.end(), [](const BoxRays& x, const BoxRays& y) {
    return x.zmin != y.zmin ? x.zmin < y.zmin : x.id < y.id;
  });

  const Eigen::Vector3f room_o = o - room_.center;
  const float gain = static_cast<float>(255.0 * config_.exposure);
  const float sigma = static_cast<float>(config_.noise_sigma);
  const float none_albedo = static_cast<float>(config_.none_albedo);
  // Noise: one seed per image from the caller's Rng, one stream per row (rows may render in
  // parallel; the image does not depend on the thread count).
  const std::uint64_t noise_seed = noise != nullptr ? noise->next_u64() : 0;
  const bool add_noise = noise != nullptr && sigma > 0;
  const auto render_rows = [&](const cv::Range& range) {
  std::vector<int> active;
  active.reserve(rays.size());
  for (int v = range.start; v < range.end; ++v) {
    Rng row_rng(noise_seed + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(v + 1));
    active.clear();
    for (std::size_t k = 0; k < rays.size(); ++k) {
      if (v >= rays[k].v0 && v <= rays[k].v1) active.push_back(static_cast<int>(k));
    }
    auto* out = gray->ptr<unsigned char>(v);
    float* dout = depth ? depth->ptr<float>(v) : nullptr;
    const float fv = static_cast<float>(v);
    for (int u = 0; u < W; ++u) {
      const float fu = static_cast<float>(u);
      const Eigen::Vector3f d = A * fu + B * fv + C;
      // Room: the exit face.
      float tbest = std::numeric_limits<float>::infinity();
      int axis = 0;
      bool positive = false;
      for (int k = 0; k < 3; ++k) {
        const float dk = d[k];
        if (dk == 0.0f) continue;
        const float t = ((dk > 0 ? room_.half[k] : -room_.half[k]) - room_o[k]) / dk;
        if (t < tbest) tbest = t, axis = k, positive = dk > 0;
      }
      const Box* hit = &room_;
      Eigen::Vector3f q = room_o + tbest * d;
      Eigen::Vector3f dl = d;
      for (int k : active) {
        const BoxRays& br = rays[k];
        if (br.zmin >= tbest) break;
        if (u < br.u0 || u > br.u1) continue;
        const Eigen::Vector3f db = br.a * fu + br.b * fv + br.c;
        const Box& b = boxes_[br.id];
        float tn = -std::numeric_limits<float>::infinity(), tf = std::numeric_limits<float>::infinity();
        int ax = 0;
        for (int j = 0; j < 3; ++j) {
          const float dj = db[j] == 0.0f ? 1e-20f : db[j];
          const float inv = 1.0f / dj;
          float t1 = (-b.half[j] - br.o[j]) * inv;
          float t2 = (b.half[j] - br.o[j]) * inv;
          if (t1 > t2) std::swap(t1, t2);
          if (t1 > tn) tn = t1, ax = j;
          tf = std::min(tf, t2);
        }
        if (tn <= tf && tn > near && tn < tbest) {
          tbest = tn;
          axis = ax;
          positive = db[ax] < 0;  // entering through the +axis face when moving towards -axis
          hit = &b;
          q = br.o + tn * db;
          dl = db;
        }
      }
      const int face = 2 * axis + (positive ? 1 : 0);
      float albedo = none_albedo;
      if (hit->texture != 0) {
        const int i = (axis + 1) % 3, j = (axis + 2) % 3;
        const float s = q[i] + hit->half[i] + hit->offset[face].x();
        const float t = q[j] + hit->half[j] + hit->offset[face].y();
        const float dd = dl.squaredNorm();
        const float fp = tbest * dd / (fmin * std::max(std::abs(dl[axis]), 1e-6f));
        albedo = sample_texture(hit->texture == 1 ? rich_ : grid_, s, t, fp);
      }
      float value = gain * albedo * hit->shade[face];
      if (add_noise) {
        // Approximately normal: the sum of four 16-bit uniforms (Irwin-Hall), unit variance.
        const std::uint64_t r = row_rng.next_u64();
        const float sum = static_cast<float>((r & 0xffff) + ((r >> 16) & 0xffff) + ((r >> 32) & 0xffff) + (r >> 48));
        value += sigma * (sum * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
      }
      out[u] = static_cast<unsigned char>(std::clamp(value + 0.5f, 0.0f, 255.0f));
      if (dout) dout[u] = tbest;
    }
  }
  };
  if (config_.parallel) {
    cv::parallel_for_(cv::Range(0, H), render_rows, 16.0);
  } else {
    render_rows(cv::Range(0, H));
  }
  return {};
}

}  // namespace apace
