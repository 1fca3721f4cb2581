// Box-face rasterising renderer with a per-pixel ray-casting reference (see renderer.hpp).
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

// A mip chain as raw rows: the shading loop samples two levels per pixel.
struct FlatMips {
  struct Level {
    const float* data;
    std::size_t stride;  // floats per row
    int mask;            // size - 1 (power of two)
    float inv_scale;     // 1 / texel size of the level, metres
  };
  std::array<Level, 16> levels{};
  int last = 0;
  float inv_texel = 1.0f;
  float mean = 0.0f;  // the 1 x 1 level
};

FlatMips flatten(const Renderer::Texture2D& tex) {
  FlatMips m;
  m.last = std::min(static_cast<int>(tex.levels.size()), 16) - 1;
  m.inv_texel = static_cast<float>(1.0 / tex.texel_m);
  for (int l = 0; l <= m.last; ++l) {
    const cv::Mat& lvl = tex.levels[l];
    m.levels[l] = {lvl.ptr<float>(0), lvl.step1(), lvl.cols - 1, static_cast<float>(1.0 / (tex.texel_m * (1 << l)))};
  }
  m.mean = tex.levels[m.last].at<float>(0, 0);
  return m;
}

// Bilinear sample of one mip level with wrap-around.
inline float sample_level(const FlatMips::Level& lvl, float x, float y) noexcept {
  // Texture coordinates are >= -0.5 (surface coordinates are non-negative): floor by
  // truncation after a shift.
  const int ix = static_cast<int>(x + 1.0f) - 1;
  const int iy = static_cast<int>(y + 1.0f) - 1;
  const float ax = x - static_cast<float>(ix);
  const float ay = y - static_cast<float>(iy);
  const int x0 = ix & lvl.mask;
  const int y0 = iy & lvl.mask;
  const int x1 = (x0 + 1) & lvl.mask;
  const int y1 = (y0 + 1) & lvl.mask;
  const float* r0 = lvl.data + static_cast<std::size_t>(y0) * lvl.stride;
  const float* r1 = lvl.data + static_cast<std::size_t>(y1) * lvl.stride;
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
inline float sample_texture(const FlatMips& tex, float s, float t, float fp) noexcept {
  const float level = fast_log2(std::max(fp * tex.inv_texel, 1e-6f));
  if (level <= 0.0f) {
    const FlatMips::Level& l = tex.levels[0];
    return sample_level(l, s * l.inv_scale - 0.5f, t * l.inv_scale - 0.5f);
  }
  if (level >= static_cast<float>(tex.last)) return tex.mean;
  const int l0 = static_cast<int>(level);
  const float a = level - static_cast<float>(l0);
  const FlatMips::Level& f0 = tex.levels[l0];
  const FlatMips::Level& f1 = tex.levels[l0 + 1];
  const float v0 = sample_level(f0, s * f0.inv_scale - 0.5f, t * f0.inv_scale - 0.5f);
  const float v1 = sample_level(f1, s * f1.inv_scale - 0.5f, t * f1.inv_scale - 0.5f);
  return v0 + a * (v1 - v0);
}

float face_shade(const Eigen::Vector3f& normal) {
  const Eigen::Vector3f light = Eigen::Vector3f(0.4f, 0.25f, 0.88f).normalized();
  return 0.7f + 0.25f * normal.dot(light);
}

int texture_index(Texture t) { return t == Texture::kRich ? 1 : (t == Texture::kGrid ? 2 : 0); }

// Camera rays of one surface owner (the room or a box) in its own frame for one pose: the
// camera position o and the linear map (u, v) -> ray direction a u + b v + c. The direction's
// camera-frame z is 1, so a ray parameter is a z-depth.
struct OwnerRays {
  Eigen::Vector3f o, a, b, c;
};

// Ray-cast reference: the screen rectangle that may see a box (inclusive) and a bound on its
// hits' depth (the smallest z-depth of its corners, 0 when one is behind).
struct BoxRect {
  int u0, u1, v0, v1;
  float zmin;
  int id;
};

// One front-facing box face (or inner room face), clipped at the near plane, projected to pixels (convex, up to 5
// vertices). plane is the face's coordinate minus the camera's along its axis, in the box frame.
struct FacePoly {
  std::array<Eigen::Vector2f, 5> p;
  int n = 0;
  int owner = 0, axis = 0, face = 0;  // owner 0: the room (an inner face), 1 + i: box i
  float plane = 0;
  int v0 = 0, v1 = -1;  // rows with pixel centres inside (inclusive)
};

// Everything of one pose that the row bands need.
struct PoseView {
  std::vector<OwnerRays> rays;   // [0] the room, [1 + i] box i
  std::vector<BoxRect> rects;    // ray-cast reference only, front to back
  std::vector<FacePoly> faces;   // rasteriser only
};

// Pixel span [u0, u1] of a convex polygon's interior on row y. A shared edge gives both faces
// the same x: its end points are ordered the same way (by y, then x) whichever face asks.
inline bool polygon_span(const FacePoly& f, float y, int width, int* u0, int* u1) noexcept {
  float xmin = std::numeric_limits<float>::infinity(), xmax = -xmin;
  for (int k = 0; k < f.n; ++k) {
    Eigen::Vector2f p = f.p[k], q = f.p[(k + 1) % f.n];
    if (p.y() > q.y() || (p.y() == q.y() && p.x() > q.x())) std::swap(p, q);
    if (y < p.y() || y > q.y()) continue;
    if (p.y() == q.y()) {
      xmin = std::min(xmin, p.x()), xmax = std::max(xmax, q.x());
      continue;
    }
    const float x = p.x() + (y - p.y()) * (q.x() - p.x()) / (q.y() - p.y());
    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
  }
  if (!(xmin <= xmax)) return false;
  *u0 = static_cast<int>(std::max(0.0f, std::ceil(xmin)));
  *u1 = static_cast<int>(std::min(static_cast<float>(width - 1), std::floor(xmax)));
  return *u0 <= *u1;
}

// Rows are rendered in bands of this many (z-buffer and ids stay in cache).
constexpr int kBandRows = 16;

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
      !(config.none_albedo >= 0 && config.none_albedo <= 1) || !(config.near_m > 0) || config.blur_subframes < 1 ||
      config.blur_subframes > 64) {
    return make_error(ErrorCode::kInvalidArgument, "renderer: noise_sigma >= 0, exposure > 0, grid_cell_m > 0, "
                                                   "none_albedo in [0, 1], near_m > 0 and blur_subframes in [1, 64] "
                                                   "are required");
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
  return render_poses(&T_world_cam, 1, 0, noise, gray, depth);
}

Status Renderer::render_exposure(const Eigen::Isometry3d& T_open, const Eigen::Isometry3d& T_close, Rng* noise,
                                 cv::Mat* gray, cv::Mat* depth) const {
  if (!T_open.matrix().allFinite() || !T_close.matrix().allFinite()) {
    return make_error(ErrorCode::kInvalidArgument, "renderer: non-finite camera pose");
  }
  const int n = config_.blur_subframes;
  const Eigen::Quaterniond q0(T_open.linear()), q1(T_close.linear());
  const bool still = T_open.matrix() == T_close.matrix();
  const auto at = [&](double f) {
    if (still) return T_open;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q0.slerp(f, q1).toRotationMatrix();
    t.translation() = (1.0 - f) * T_open.translation() + f * T_close.translation();
    return t;
  };
  std::array<Eigen::Isometry3d, 65> poses;
  for (int k = 0; k < n; ++k) poses[k] = at((k + 0.5) / n);
  // An odd count has the halfway pose among the sub-frames; an even one renders it for the
  // depth only.
  if (n % 2 == 1) return render_poses(poses.data(), n, n / 2, noise, gray, depth);
  poses[n] = at(0.5);
  return render_poses(poses.data(), n, n, noise, gray, depth);
}

Status Renderer::render_poses(const Eigen::Isometry3d* poses, int shaded, int depth_index, Rng* noise, cv::Mat* gray,
                              cv::Mat* depth) const {
  if (gray == nullptr) return make_error(ErrorCode::kInvalidArgument, "renderer: no output image");
  const int npose = std::max(shaded, depth_index + 1);
  for (int k = 0; k < npose; ++k) {
    if (!poses[k].matrix().allFinite()) return make_error(ErrorCode::kInvalidArgument, "renderer: non-finite camera pose");
    const Eigen::Vector3f o = poses[k].translation().cast<float>();
    if ((o.array() <= room_min_.array()).any() || (o.array() >= room_max_.array()).any()) {
      return make_error(ErrorCode::kInvalidArgument, "renderer: camera outside the room");
    }
  }
  const int W = camera_.width_px;
  const int H = camera_.height_px;
  gray->create(H, W, CV_8UC1);
  if (depth) depth->create(H, W, CV_32FC1);

  const float fx = static_cast<float>(camera_.fx), fy = static_cast<float>(camera_.fy);
  const float cx = static_cast<float>(camera_.cx), cy = static_cast<float>(camera_.cy);
  const float fmin = std::min(fx, fy);
  const float near = static_cast<float>(config_.near_m);
  const bool ray_cast = config_.ray_cast_reference;

  // Per pose: rays per owner; the ray caster's box rectangles or the rasteriser's faces.
  std::vector<PoseView> views(static_cast<std::size_t>(npose));
  for (int k = 0; k < npose; ++k) {
    PoseView& pv = views[k];
    const Eigen::Matrix3f R = poses[k].linear().cast<float>();
    const Eigen::Vector3f o = poses[k].translation().cast<float>();
    const Eigen::Vector3f A = R.col(0) / fx;
    const Eigen::Vector3f B = R.col(1) / fy;
    const Eigen::Vector3f C = R.col(2) - cx * A - cy * B;
    const Eigen::Matrix3f Rt = R.transpose();
    pv.rays.push_back(OwnerRays{o - room_.center, A, B, C});
    // Rasteriser: face f (axis f / 2, + side when odd) of an owner whose corners in the camera
    // frame are pc (bit k of the index: + along the owner's axis k), clipped at z = near and
    // projected; a cut point is computed from its front end, so both faces of an edge get the
    // same point and the same pixel spans along it.
    const auto add_face = [&](const std::array<Eigen::Vector3f, 8>& pc, int owner, int f, const Eigen::Vector3f& half,
                              const Eigen::Vector3f& o_owner) {
      const int ax = f / 2;
      const bool positive = f % 2 == 1;
      const int ia = (ax + 1) % 3, ja = (ax + 2) % 3;
      const int base = positive ? 1 << ax : 0;
      const int quad[4] = {base, base | 1 << ia, base | 1 << ia | 1 << ja, base | 1 << ja};
      FacePoly fp;
      fp.owner = owner, fp.axis = ax, fp.face = f;
      fp.plane = (positive ? half[ax] : -half[ax]) - o_owner[ax];
      const auto cut = [near](const Eigen::Vector3f& front, const Eigen::Vector3f& back) -> Eigen::Vector3f {
        return front + (back - front) * ((near - front.z()) / (back.z() - front.z()));
      };
      std::array<Eigen::Vector3f, 5> clipped;
      int n = 0;
      for (int e = 0; e < 4; ++e) {
        const Eigen::Vector3f& p = pc[quad[e]];
        const Eigen::Vector3f& q = pc[quad[(e + 1) % 4]];
        const bool pin = p.z() >= near, qin = q.z() >= near;
        if (pin) clipped[n++] = p;
        if (pin != qin) clipped[n++] = pin ? cut(p, q) : cut(q, p);
      }
      if (n < 3) return;
      float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
      for (int e = 0; e < n; ++e) {
        fp.p[e] = Eigen::Vector2f(fx * clipped[e].x() / clipped[e].z() + cx, fy * clipped[e].y() / clipped[e].z() + cy);
        umin = std::min(umin, fp.p[e].x()), umax = std::max(umax, fp.p[e].x());
        vmin = std::min(vmin, fp.p[e].y()), vmax = std::max(vmax, fp.p[e].y());
      }
      fp.n = n;
      if (umax < 0.0f || umin > static_cast<float>(W - 1) || !(vmax >= 0.0f) || vmin > static_cast<float>(H - 1)) return;
      fp.v0 = static_cast<int>(std::max(0.0f, std::ceil(vmin)));
      fp.v1 = static_cast<int>(std::min(static_cast<float>(H - 1), std::floor(vmax)));
      if (fp.v0 <= fp.v1) pv.faces.push_back(fp);
    };
    if (!ray_cast) {
      // The room first (every inner face is seen from inside), so boxes reaching out of the
      // room lose against its walls like in the ray caster.
      std::array<Eigen::Vector3f, 8> pc;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3f corner(c & 1 ? room_.half.x() : -room_.half.x(), c & 2 ? room_.half.y() : -room_.half.y(),
                                     c & 4 ? room_.half.z() : -room_.half.z());
        pc[c] = Rt * (corner + room_.center - o);
      }
      for (int f = 0; f < 6; ++f) add_face(pc, 0, f, room_.half, pv.rays[0].o);
    }
    for (std::size_t i = 0; i < boxes_.size(); ++i) {
      const Box& b = boxes_[i];
      const Eigen::Matrix3f rbt = b.r_wb.transpose();
      const OwnerRays br{rbt * (o - b.center), rbt * A, rbt * B, rbt * C};
      pv.rays.push_back(br);
      std::array<Eigen::Vector3f, 8> pc;  // corners in the camera frame; bit k of the index: + along box axis k
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3f corner(c & 1 ? b.half.x() : -b.half.x(), c & 2 ? b.half.y() : -b.half.y(),
                                     c & 4 ? b.half.z() : -b.half.z());
        pc[c] = Rt * (b.r_wb * corner + b.center - o);
      }
      if (ray_cast) {
        // The screen rectangle of the projected corners: the whole image when a corner lies
        // behind the camera and another in front; skipped when all corners are behind.
        BoxRect rect;
        int behind = 0;
        rect.zmin = std::numeric_limits<float>::infinity();
        rect.id = static_cast<int>(i);
        float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
        for (const Eigen::Vector3f& p : pc) {
          rect.zmin = std::min(rect.zmin, std::max(p.z(), 0.0f));
          if (p.z() <= near) {
            ++behind;
            continue;
          }
          const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
          umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
        }
        if (behind == 8) continue;
        if (behind > 0) {
          rect.u0 = 0, rect.u1 = W - 1, rect.v0 = 0, rect.v1 = H - 1;
        } else {
          rect.u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
          rect.u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)) + 1);
          rect.v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
          rect.v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)) + 1);
          if (rect.u0 > rect.u1 || rect.v0 > rect.v1) continue;
        }
        pv.rects.push_back(rect);
        continue;
      }
      // Front faces: the camera is outside the face's plane (a ray can enter there).
      for (int f = 0; f < 6; ++f) {
        const int ax = f / 2;
        const bool positive = f % 2 == 1;
        if (positive ? br.o[ax] > b.half[ax] : br.o[ax] < -b.half[ax]) add_face(pc, 1 + static_cast<int>(i), f, b.half, br.o);
      }
    }
    // Ray caster: front to back, a pixel stops testing boxes once the next one cannot be nearer.
    std::sort(pv.rects.begin(), pv.rects.end(), [](const BoxRect& x, const BoxRect& y) {
      return x.zmin != y.zmin ? x.zmin < y.zmin : x.id < y.id;
    });
  }
  // The room's exit face along a ray: z-depth and surface id.
  const auto room_exit = [this](const Eigen::Vector3f& ro, const Eigen::Vector3f& d, int* surf) {
    float tbest = std::numeric_limits<float>::infinity();
    int axis = 0;
    bool positive = false;
    for (int k = 0; k < 3; ++k) {
      const float dk = d[k];
      if (dk == 0.0f) continue;
      const float t = ((dk > 0 ? room_.half[k] : -room_.half[k]) - ro[k]) / dk;
      if (t < tbest) tbest = t, axis = k, positive = dk > 0;
    }
    *surf = 2 * axis + (positive ? 1 : 0);
    return tbest;
  };

  // Visibility of rows [r0, r1) from one pose: z-depth and surface id per pixel
  // (0..5 room faces, 6 + 6 * box + face).
  const auto visibility = [&](const PoseView& pv, int r0, int r1, float* tbuf, int* sbuf) {
    const OwnerRays& room = pv.rays[0];
    if (ray_cast) {
      std::vector<int> active;
      active.reserve(pv.rects.size());
      for (int v = r0; v < r1; ++v) {
        active.clear();
        for (std::size_t k = 0; k < pv.rects.size(); ++k) {
          if (v >= pv.rects[k].v0 && v <= pv.rects[k].v1) active.push_back(static_cast<int>(k));
        }
        const float fv = static_cast<float>(v);
        float* trow = tbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
        int* srow = sbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
        for (int u = 0; u < W; ++u) {
          const float fu = static_cast<float>(u);
          const Eigen::Vector3f d = room.a * fu + room.b * fv + room.c;
          int surf = 0;
          float tbest = room_exit(room.o, d, &surf);
          for (int k : active) {
            const BoxRect& rect = pv.rects[k];
            if (rect.zmin >= tbest) break;
            if (u < rect.u0 || u > rect.u1) continue;
            const OwnerRays& br = pv.rays[1 + rect.id];
            const Eigen::Vector3f db = br.a * fu + br.b * fv + br.c;
            const Box& b = boxes_[rect.id];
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
              // entering through the +axis face when moving towards -axis
              surf = 6 + 6 * rect.id + 2 * ax + (db[ax] < 0 ? 1 : 0);
            }
          }
          trow[u] = tbest;
          srow[u] = surf;
        }
      }
      return;
    }
    const int n = (r1 - r0) * W;
    std::fill(tbuf, tbuf + n, std::numeric_limits<float>::infinity());
    std::fill(sbuf, sbuf + n, -1);
    for (const FacePoly& fp : pv.faces) {
      const OwnerRays& r = pv.rays[fp.owner];
      const float ka = r.a[fp.axis], kb = r.b[fp.axis], kc = r.c[fp.axis];
      const int id = 6 * fp.owner + fp.face;
      const float plane = fp.plane;
      for (int v = std::max(fp.v0, r0); v <= std::min(fp.v1, r1 - 1); ++v) {
        const float fv = static_cast<float>(v);
        int u0 = 0, u1 = -1;
        if (!polygon_span(fp, fv, W, &u0, &u1)) continue;
        float* trow = tbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
        int* srow = sbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
        const float kv = kb * fv;
        // The ray caster's depth for this face, the same arithmetic (room: the exit face's
        // division; box: the slab test's reciprocal).
        if (fp.owner == 0) {
          for (int u = u0; u <= u1; ++u) {
            const float t = plane / (ka * static_cast<float>(u) + kv + kc);
            const float cur = trow[u];
            const bool win = (t > near) & (t < cur);
            trow[u] = win ? t : cur;
            srow[u] = win ? id : srow[u];
          }
        } else {
          for (int u = u0; u <= u1; ++u) {
            // (den == 0 gives an infinite or NaN t that never wins, like the slab test's 1e-20.)
            const float t = plane * (1.0f / (ka * static_cast<float>(u) + kv + kc));
            const float cur = trow[u];
            const bool win = (t > near) & (t < cur);
            trow[u] = win ? t : cur;
            srow[u] = win ? id : srow[u];
          }
        }
      }
    }
    // Pixels no room face covered (rounding on a room edge): the room's exit face.
    for (int v = r0; v < r1; ++v) {
      float* trow = tbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
      int* srow = sbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
      for (int u = 0; u < W; ++u) {
        if (srow[u] >= 0) continue;
        const Eigen::Vector3f d = room.a * static_cast<float>(u) + room.b * static_cast<float>(v) + room.c;
        trow[u] = room_exit(room.o, d, &srow[u]);
      }
    }
  };

  const float gain = static_cast<float>(255.0 * config_.exposure);
  const float none_albedo = static_cast<float>(config_.none_albedo);
  // Per surface id: what its shading needs (owner, the face's axes and texture placement).
  struct Surface {
    int owner, axis, i, j;
    float s0, t0;  // texture coordinate at the box-frame origin: half extent + the face's offset
    float grey;    // gain x shading (x albedo for untextured surfaces)
    const FlatMips* tex;
  };
  const FlatMips rich = flatten(rich_), grid = flatten(grid_);
  std::vector<Surface> surfaces(6 * (1 + boxes_.size()));
  for (std::size_t id = 0; id < surfaces.size(); ++id) {
    const int owner = static_cast<int>(id / 6), face = static_cast<int>(id % 6);
    const Box& b = owner == 0 ? room_ : boxes_[owner - 1];
    const int axis = face / 2, i = (axis + 1) % 3, j = (axis + 2) % 3;
    const FlatMips* tex = b.texture == 1 ? &rich : (b.texture == 2 ? &grid : nullptr);
    surfaces[id] = {owner, axis, i, j, b.half[i] + b.offset[face].x(), b.half[j] + b.offset[face].y(),
                    gain * b.shade[face] * (tex ? 1.0f : none_albedo), tex};
  }
  // Grey value (before noise) of rows [r0, r1) from their visibility; added into acc.
  const auto shade = [&](const PoseView& pv, int r0, int r1, const float* tbuf, const int* sbuf, float* acc) {
    for (int v = r0; v < r1; ++v) {
      const float fv = static_cast<float>(v);
      const float* trow = tbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
      const int* srow = sbuf + static_cast<std::ptrdiff_t>(v - r0) * W;
      float* arow = acc + static_cast<std::ptrdiff_t>(v - r0) * W;
      for (int u = 0; u < W; ++u) {
        const Surface& sf = surfaces[static_cast<std::size_t>(srow[u])];
        if (sf.tex == nullptr) {
          arow[u] += sf.grey;
          continue;
        }
        const OwnerRays& r = pv.rays[sf.owner];
        const float tbest = trow[u];
        const Eigen::Vector3f dl = r.a * static_cast<float>(u) + r.b * fv + r.c;
        const Eigen::Vector3f q = r.o + tbest * dl;
        const float fp = tbest * dl.squaredNorm() / (fmin * std::max(std::abs(dl[sf.axis]), 1e-6f));
        arow[u] += sf.grey * sample_texture(*sf.tex, q[sf.i] + sf.s0, q[sf.j] + sf.t0, fp);
      }
    }
  };

  const float sigma = static_cast<float>(config_.noise_sigma);
  // Noise: one seed per image from the caller's Rng, one stream per row (rows may render in
  // parallel; the image does not depend on the thread count).
  const std::uint64_t noise_seed = noise != nullptr ? noise->next_u64() : 0;
  const bool add_noise = noise != nullptr && sigma > 0;
  const float inv_shaded = 1.0f / static_cast<float>(shaded);
  const int bands = (H + kBandRows - 1) / kBandRows;
  const auto render_bands = [&](const cv::Range& range) {
    thread_local std::vector<float> tbuf, acc;
    thread_local std::vector<int> sbuf;
    const std::size_t cells = static_cast<std::size_t>(kBandRows) * static_cast<std::size_t>(W);
    if (tbuf.size() < cells) tbuf.resize(cells), acc.resize(cells), sbuf.resize(cells);
    for (int band = range.start; band < range.end; ++band) {
      const int r0 = band * kBandRows, r1 = std::min(H, r0 + kBandRows);
      std::fill(acc.begin(), acc.begin() + static_cast<std::ptrdiff_t>((r1 - r0) * W), 0.0f);
      for (int k = 0; k < npose; ++k) {
        visibility(views[k], r0, r1, tbuf.data(), sbuf.data());
        if (depth && k == depth_index) {
          for (int v = r0; v < r1; ++v) {
            std::memcpy(depth->ptr<float>(v), tbuf.data() + static_cast<std::ptrdiff_t>(v - r0) * W, sizeof(float) * W);
          }
        }
        if (k < shaded) shade(views[k], r0, r1, tbuf.data(), sbuf.data(), acc.data());
      }
      for (int v = r0; v < r1; ++v) {
        float* arow = acc.data() + static_cast<std::ptrdiff_t>(v - r0) * W;
        if (shaded > 1) {
          for (int u = 0; u < W; ++u) arow[u] *= inv_shaded;
        }
        if (add_noise) {
          // Approximately normal: the sum of four 16-bit uniforms (Irwin-Hall), unit variance.
          Rng row_rng(noise_seed + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(v + 1));
          for (int u = 0; u < W; ++u) {
            const std::uint64_t r = row_rng.next_u64();
            const int sum = static_cast<int>((r & 0xffff) + ((r >> 16) & 0xffff) + ((r >> 32) & 0xffff) + (r >> 48));
            arow[u] += sigma * (static_cast<float>(sum) * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
          }
        }
        auto* out = gray->ptr<unsigned char>(v);
        for (int u = 0; u < W; ++u) {
          out[u] = static_cast<unsigned char>(static_cast<int>(std::min(std::max(arow[u] + 0.5f, 0.0f), 255.0f)));
        }
      }
    }
  };
  if (config_.parallel) {
    cv::parallel_for_(cv::Range(0, bands), render_bands, static_cast<double>(bands));
  } else {
    render_bands(cv::Range(0, bands));
  }
  return {};
}

}  // namespace apace
