#pragma once
// A grayscale camera renderer for scenario worlds: the room (inner faces of the world box) and
// the scenario's boxes (axis-aligned up to a yaw). Visibility by rasterising the boxes'
// front faces (clipped at the near plane) into a z-buffer whose depths are the exact
// ray-plane depths at the pixel centres; pixels no box covers see the room. The per-pixel
// ray caster it replaced is kept as a reference (RenderConfig::ray_cast_reference): it gives
// the same depth wherever both pick the same face, i.e. everywhere but on silhouette pixels.
// A per-pixel depth image comes for free. Each surface shows its
// scenario texture, sampled with a level of detail matched to the pixel footprint
// (box-filtered mipmaps, trilinear), so textures do not alias:
//   rich  random high-contrast blobs, bars and triangles (a seeded 2.56 m tile, 5 mm texels;
//         every face gets its own seeded offset into it)
//   grid  a regular checkerboard of grid_cell_m cells (it aliases for KLT under large parallax)
//   none  uniform albedo
// A fixed directional shading per face orientation makes room edges visible. Sensor noise
// (Gaussian, noise_sigma grey levels) is drawn fresh for every image from the caller's Rng.
//
// Camera frame: OpenCV optical frame (x right, y down, z forward). Pixel centres are at
// integer coordinates; a camera point (x, y, z) projects to (fx x/z + cx, fy y/z + cy).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "apace/core/error.hpp"
#include "apace/core/rng.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace {

struct PinholeCamera {
  int width_px = 640;
  int height_px = 480;
  double fx = 343.2, fy = 442.1;  // fx and fy differ for 86 x 57 deg at 640 x 480
  double cx = 319.5, cy = 239.5;

  // fx = (width / 2) / tan(hfov / 2), fy = (height / 2) / tan(vfov / 2), centre in the middle.
  static PinholeCamera from_spec(const CameraSpec& spec) noexcept;
  // Pixel of a camera-frame point (z > 0 assumed).
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const noexcept {
    return {fx * p_cam.x() / p_cam.z() + cx, fy * p_cam.y() / p_cam.z() + cy};
  }
};

struct RenderConfig {
  double noise_sigma = 2.0;         // grey levels (0..255), fresh per image
  double exposure = 1.0;            // gain on albedo x shading (1: white surface -> ~230)
  std::uint64_t texture_seed = 1;   // scene texture: blob layout and per-face offsets
  double grid_cell_m = 0.10;        // checkerboard cell of "grid" surfaces
  double none_albedo = 0.80;        // "none" surfaces
  double near_m = 0.02;             // hits closer than this are ignored
  bool parallel = false;            // rows in OpenCV's thread pool (same image either way)
  int blur_subframes = 8;           // sub-frames averaged by render_exposure (1..64)
  bool ray_cast_reference = false;  // per-pixel ray casting instead of rasterising (slower; tests)
};

// Surface ids in the depth/ids output: 0..5 the room faces, 6 + 6 * box + face for boxes.
class Renderer {
 public:
  static Result<Renderer> create(const Scenario& scenario, const PinholeCamera& camera, const RenderConfig& config);

  // Renders from camera pose T_world_cam (optical frame). gray: CV_8UC1, depth: CV_32FC1
  // z-depth in metres (optional, may be null). noise may be null (no sensor noise).
  // Errors: a non-finite pose, or a camera outside the room.
  Status render(const Eigen::Isometry3d& T_world_cam, Rng* noise, cv::Mat* gray, cv::Mat* depth) const;

  // Motion blur: the camera moves from T_open (shutter opens) to T_close (shutter closes);
  // gray is the mean of config().blur_subframes sub-frames at the poses (k + 0.5) / N of the
  // way (translation linear, rotation slerp), with one noise draw on the mean; depth is the
  // z-depth from the halfway pose. Deterministic for a given noise Rng state. Same errors as
  // render(), for either pose.
  Status render_exposure(const Eigen::Isometry3d& T_open, const Eigen::Isometry3d& T_close, Rng* noise, cv::Mat* gray,
                         cv::Mat* depth) const;

  const PinholeCamera& camera() const noexcept { return camera_; }
  const RenderConfig& config() const noexcept { return config_; }

  struct Texture2D {  // square power-of-two mip chain, level 0 first, values in [0, 1]
    std::vector<cv::Mat> levels;  // CV_32FC1
    double texel_m = 0.005;
  };

 private:
  struct Box {
    Eigen::Matrix3f r_wb;          // box axes in the world
    Eigen::Vector3f center, half;
    std::array<float, 6> shade{};  // per face
    std::array<Eigen::Vector2f, 6> offset;  // texture offset per face, metres
    int texture = 0;               // 0 none, 1 rich, 2 grid
  };
  Renderer() = default;
  // Shades poses[0..shaded) into their mean; depth from poses[depth_index] (may be == shaded:
  // a visibility-only pose).
  Status render_poses(const Eigen::Isometry3d* poses, int shaded, int depth_index, Rng* noise, cv::Mat* gray,
                      cv::Mat* depth) const;
  PinholeCamera camera_;
  RenderConfig config_;
  Box room_;
  std::vector<Box> boxes_;
  Texture2D rich_, grid_;
  Eigen::Vector3f room_min_, room_max_;
};

// The stated camera extrinsic: a forward-looking stereo pair on the body (FLU, thrust = +z).
// The left camera sits forward_m ahead of the body origin, its optical axis along body +x,
// image x along body -y (right), image y along body -z (down); the right camera is baseline_m
// further along image +x (D435: 50 mm).
struct StereoRig {
  double baseline_m = 0.05;
  double forward_m = 0.10;
  Eigen::Isometry3d T_body_left() const noexcept;
  Eigen::Isometry3d T_body_right() const noexcept;
  // Rotation from the optical frame to the body frame.
  static Eigen::Matrix3d R_body_optical() noexcept;
};

// Builds the rich and grid textures (exposed for tests).
Renderer::Texture2D make_rich_texture(std::uint64_t seed, int size_px, double texel_m);
Renderer::Texture2D make_grid_texture(double cell_m, int size_px);

}  // namespace apace
