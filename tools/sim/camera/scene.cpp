#include "camera/scene.hpp"

#include <opencv2/core.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace gazestab::camera {

cv::Mat make_texture(std::uint64_t seed, const TextureSpec& spec) {
  if (spec.size_log2 < 3 || spec.size_log2 > 13) {
    throw std::invalid_argument("make_texture: size_log2 must be in [3, 13]");
  }
  if (!(spec.finest_wavelength_texels >= 2.0) ||
      !(spec.coarsest_wavelength_texels > spec.finest_wavelength_texels)) {
    throw std::invalid_argument("make_texture: need 2 <= finest < coarsest wavelength");
  }
  const int n = 1 << spec.size_log2;
  cv::Mat noise(n, n, CV_32FC1);
  cv::RNG rng(seed == 0 ? 0x9E3779B97F4A7C15ULL : seed);  // cv::RNG treats 0 specially
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);

  cv::Mat spectrum;
  cv::dft(noise, spectrum, cv::DFT_COMPLEX_OUTPUT);
  const double f_hi = 1.0 / spec.finest_wavelength_texels;
  const double f_lo = 1.0 / spec.coarsest_wavelength_texels;
  const double inv_n = 1.0 / static_cast<double>(n);
  const double inv_lo2 = 1.0 / (f_lo * f_lo);
  const double inv_hi2 = 1.0 / (f_hi * f_hi);
  for (int r = 0; r < n; ++r) {
    const double fr = static_cast<double>(r <= n / 2 ? r : r - n) * inv_n;
    auto* row = spectrum.ptr<cv::Vec2f>(r);
    for (int c = 0; c < n; ++c) {
      const double fc = static_cast<double>(c <= n / 2 ? c : c - n) * inv_n;
      const double f2 = fr * fr + fc * fc;
      double a = 0.0;
      if (f2 > 0.0) {
        const double hi2 = f2 * inv_hi2;
        a = (1.0 - std::exp(-f2 * inv_lo2)) / std::sqrt(f2) * std::exp(-hi2 * hi2);
      }
      row[c] *= static_cast<float>(a);
    }
  }
  cv::Mat texture;
  cv::idft(spectrum, texture, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);

  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(texture, mean, stddev);
  const double gain = stddev[0] > 0.0 ? spec.stddev / stddev[0] : 0.0;
  texture.convertTo(texture, CV_32FC1, gain, spec.mean - gain * mean[0]);
  cv::min(texture, 255.0, texture);
  cv::max(texture, 0.0, texture);
  return texture;
}

void Scene::add(TexturedPlane plane) {
  constexpr double kTol = 1e-9;
  if (std::abs(plane.axis_u_root.norm() - 1.0) > kTol ||
      std::abs(plane.axis_v_root.norm() - 1.0) > kTol ||
      std::abs(plane.axis_u_root.dot(plane.axis_v_root)) > kTol) {
    throw std::invalid_argument("Scene::add: plane axes must be unit and orthogonal");
  }
  if (!(plane.half_u > 0.0) || (plane.shape == Shape::Rectangle && !(plane.half_v > 0.0)) ||
      !(plane.texel_m > 0.0)) {
    throw std::invalid_argument("Scene::add: sizes must be positive");
  }
  const cv::Mat& t = plane.texture;
  if (t.type() != CV_32FC1 || t.rows != t.cols || t.rows < 2 || (t.rows & (t.rows - 1)) != 0) {
    throw std::invalid_argument("Scene::add: texture must be a CV_32FC1 power-of-two square");
  }
  if (!t.isContinuous()) {
    plane.texture = t.clone();
  }
  planes_.push_back(std::move(plane));
}

namespace {

// Distinct, reproducible seeds per patch.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Texel size and finest wavelength chosen so that the finest features image at ~2.7 px at
// `distance_m` (fx ~ 257): wavelength 5 texels of 2 mm at 0.94 m.
constexpr double kTexelPerMetre = 0.002 / 0.94;

TexturedPlane facing_patch(std::string name, const Eigen::Vector3d& centre, double distance_m,
                           int log2, double mean, double stddev, std::uint64_t seed) {
  TexturedPlane p;
  p.name = std::move(name);
  p.origin_root = centre;
  p.axis_u_root = Eigen::Vector3d::UnitY();
  p.axis_v_root = Eigen::Vector3d::UnitZ();
  p.texel_m = kTexelPerMetre * distance_m;
  TextureSpec spec;
  spec.size_log2 = log2;
  spec.mean = mean;
  spec.stddev = stddev;
  p.texture = make_texture(seed, spec);
  return p;
}

}  // namespace

Scene make_default_scene(const DefaultSceneConfig& config) {
  // Nominal optical centre of the left eye at q = 0 (iCub v2; v1 differs by < 1 cm).
  const Eigen::Vector3d eye(-0.0564, -0.034, 0.3468);
  Scene scene;
  scene.background = 128.0;

  // The far patch, and the window in the wall centred on the eye's line of sight to it.
  const Eigen::Vector3d far_centre(-2.0, 0.40, 0.75);
  const double wall_fraction = (eye.x() - config.wall_x_root) / (eye.x() - far_centre.x());
  const Eigen::Vector3d window_centre = eye + wall_fraction * (far_centre - eye);
  const Eigen::Vector3d wall_centre(config.wall_x_root, 0.0, 0.35);
  {
    const double distance = eye.x() - config.wall_x_root;
    TexturedPlane wall = facing_patch("wall", wall_centre, distance, config.wall_texture_log2,
                                      128.0, 42.0, mix_seed(config.seed, 0));
    wall.half_u = 4.0;
    wall.half_v = 4.0;
    if (config.objects) {
      wall.has_hole = true;
      wall.hole_centre_u = window_centre.y() - wall_centre.y();
      wall.hole_centre_v = window_centre.z() - wall_centre.z();
      wall.hole_half_u = 0.12;
      wall.hole_half_v = 0.08;
    }
    scene.add(std::move(wall));
  }
  if (!config.objects) {
    return scene;
  }
  {
    TexturedPlane p = facing_patch("near-rect", Eigen::Vector3d(-0.55, 0.10, 0.30),
                                   eye.x() + 0.55, 8, 185.0, 28.0, mix_seed(config.seed, 1));
    p.half_u = 0.06;
    p.half_v = 0.05;
    scene.add(std::move(p));
  }
  {
    TexturedPlane p = facing_patch("disc", Eigen::Vector3d(-0.75, -0.15, 0.42), eye.x() + 0.75,
                                   8, 70.0, 25.0, mix_seed(config.seed, 2));
    p.shape = Shape::Disc;
    p.half_u = 0.06;
    p.half_v = 0.06;
    scene.add(std::move(p));
  }
  {
    TexturedPlane p = facing_patch("tilted-rect", Eigen::Vector3d(-0.80, -0.22, 0.20),
                                   eye.x() + 0.80, 8, 190.0, 25.0, mix_seed(config.seed, 3));
    // Rotated 35 deg about z_root: the patch recedes to the left.
    const Eigen::Matrix3d rz =
        Eigen::AngleAxisd(35.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    p.axis_u_root = rz * Eigen::Vector3d::UnitY();
    p.axis_v_root = Eigen::Vector3d::UnitZ();
    p.half_u = 0.05;
    p.half_v = 0.04;
    scene.add(std::move(p));
  }
  {
    TexturedPlane p = facing_patch("far", far_centre, eye.x() - far_centre.x(), 9, 75.0,
                                   30.0, mix_seed(config.seed, 4));
    p.half_u = 0.6;
    p.half_v = 0.5;
    scene.add(std::move(p));
  }
  return scene;
}

}  // namespace gazestab::camera
