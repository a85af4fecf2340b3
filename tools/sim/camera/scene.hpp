// The simulated world seen by the iCub's left camera: textured planar patches (a wall, a few
// rectangles and discs) in the root frame (x backward, y right, z up; the robot looks along -x).
// Tools/experiments code: it allocates at construction and is not real-time safe.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gazestab::camera {

/// Outline of a patch in its own plane coordinates (s_u, s_v), centred on TexturedPlane::origin_root.
enum class Shape : std::uint8_t {
  Rectangle,  ///< |s_u| <= half_u and |s_v| <= half_v
  Disc,       ///< s_u^2 + s_v^2 <= half_u^2 (half_v unused)
};

/// Band-limited random texture, generated in the Fourier domain so that it is periodic and has no
/// energy above the cut-off: white Gaussian noise filtered by
///   A(f) = (1 - exp(-(f/f_lo)^2)) * f^-1 * exp(-(f/f_hi)^4),  f in cycles/texel,
/// with f_hi = 1/finest_wavelength_texels and f_lo = 1/coarsest_wavelength_texels (a 1/f amplitude,
/// i.e. equal energy per octave as in natural images), then scaled to the given mean and standard
/// deviation and clamped to [0, 255]. Deterministic for a seed.
struct TextureSpec {
  int size_log2 = 10;                       ///< the texture is 2^size_log2 texels square
  double finest_wavelength_texels = 5.0;    ///< nothing finer survives (exp(-16) at half of it)
  double coarsest_wavelength_texels = 160.0;
  double mean = 128.0;
  double stddev = 40.0;
};

/// A CV_32FC1 texture of 2^size_log2 x 2^size_log2 texels, values in [0, 255].
cv::Mat make_texture(std::uint64_t seed, const TextureSpec& spec);

/// One planar textured patch. The plane passes through origin_root and is spanned by the unit,
/// orthogonal axes axis_u_root and axis_v_root; a point's plane coordinates are
/// s_u = axis_u . (p - origin), s_v = axis_v . (p - origin) [m]. The texture repeats (it is
/// periodic): texel (i, j) covers s_u in [i, i+1) * texel_m, s_v in [j, j+1) * texel_m around
/// the plane origin. An optional rectangular hole (a window through which farther patches show)
/// is cut out of the outline.
struct TexturedPlane {
  std::string name;
  Eigen::Vector3d origin_root = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u_root = Eigen::Vector3d::UnitY();
  Eigen::Vector3d axis_v_root = Eigen::Vector3d::UnitZ();
  Shape shape = Shape::Rectangle;
  double half_u = 1.0;  ///< [m]; the radius of a disc
  double half_v = 1.0;  ///< [m]
  bool has_hole = false;
  double hole_centre_u = 0.0, hole_centre_v = 0.0;  ///< [m], plane coordinates
  double hole_half_u = 0.0, hole_half_v = 0.0;      ///< [m]
  cv::Mat texture;        ///< CV_32FC1, square, power-of-two side (see make_texture)
  double texel_m = 0.002; ///< size of one texel on the plane [m]
};

/// A set of patches plus the grey level of rays that hit nothing. Copying a Scene is cheap: the
/// textures (cv::Mat) are shared, never written after construction.
class Scene {
 public:
  /// Adds a patch; throws std::invalid_argument when the axes are not unit and orthogonal
  /// (1e-9), the size is not positive, or the texture is not a CV_32FC1 power-of-two square.
  void add(TexturedPlane plane);
  [[nodiscard]] const std::vector<TexturedPlane>& planes() const { return planes_; }
  double background = 128.0;  ///< grey level where no patch is hit

 private:
  std::vector<TexturedPlane> planes_;
};

/// The default test scene, sized for the iCub's left eye near its q = 0 pose (optical centre about
/// (-0.06, -0.03, 0.34) m, looking along -x_root):
///   0 "wall":   plane x_root = wall_x_root (default -1.0), 8 m x 8 m centred on y = 0,
///               z = 0.35, i.e. it fills the view for +-60 deg of head rotation; 2 mm texels,
///               finest wavelength 10 mm (2.7 px at 0.94 m); a 0.24 m x 0.16 m window, centred
///               on the line of sight from the nominal eye to patch 4's centre
///               ((y, z) ~ (0.18, 0.54) on the wall), shows patch 4 (upper right of the image).
///   1 "near-rect": 0.12 m x 0.10 m at x = -0.55 (0.49 m away), right of and below the centre.
///   2 "disc":   radius 0.06 m at x = -0.75 (0.69 m away), upper left.
///   3 "tilted-rect": 0.10 m x 0.08 m at x = -0.80, rotated 35 deg about z_root, lower left.
///   4 "far":    1.2 m x 1.0 m centred at (-2.0, 0.40, 0.75) (1.94 m away), seen through the window.
/// Each patch's texel size scales with its distance (so its image features are ~2-3 px like the
/// wall's); the patches' mean greys (185, 70, 190, 75; wall 128) set them apart from the wall. Texture seeds derive from `seed`.
/// The image centre at the nominal pose sees the wall.
struct DefaultSceneConfig {
  std::uint64_t seed = 1;
  double wall_x_root = -1.0;
  bool objects = true;  ///< false: the wall alone (no window)
  int wall_texture_log2 = 10;  ///< 1024 texels of 2 mm: the wall's texture repeats every 2.05 m
};
Scene make_default_scene(const DefaultSceneConfig& config = {});

}  // namespace gazestab::camera
