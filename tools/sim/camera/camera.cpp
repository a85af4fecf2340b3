#include "camera/camera.hpp"

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace gazestab::camera {

Eigen::Matrix4d nominal_left_eye_pose() {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  // Columns: camera x, y, z axes expressed in the root frame.
  h.block<3, 1>(0, 0) = Eigen::Vector3d::UnitY();
  h.block<3, 1>(0, 1) = -Eigen::Vector3d::UnitZ();
  h.block<3, 1>(0, 2) = -Eigen::Vector3d::UnitX();
  h.block<3, 1>(0, 3) = Eigen::Vector3d(-0.0564, -0.034, 0.34685);
  return h;
}

Camera::Camera(Scene scene, const Intrinsics& intrinsics, int supersample)
    : scene_(std::move(scene)), k_(intrinsics), supersample_(supersample) {
  if (k_.width <= 0 || k_.height <= 0 || !(k_.fx > 0.0) || !(k_.fy > 0.0)) {
    throw std::invalid_argument("Camera: image size and focal lengths must be positive");
  }
  if (supersample_ < 1 || supersample_ > 8) {
    throw std::invalid_argument("Camera: supersample must be in [1, 8]");
  }
}

namespace {

// One patch expressed in the camera frame for a ray d = (x, y, 1) (normalised image
// coordinates): depth t = num / (n_c . d); plane coordinates s = o + t (b . d).
struct PlaneInCamera {
  double nx, ny, nz, num;        // n_c = R^T n,  num = n . (p0 - o)
  double bux, buy, buz, ou;      // b_u = R^T e_u, ou = e_u . (o - p0)
  double bvx, bvy, bvz, ov;
  double half_u, half_v, radius2;
  bool disc;
  bool hole;
  double hole_u0, hole_u1, hole_v0, hole_v1;
  const float* tex;
  std::int64_t mask;    // side - 1
  int shift;            // log2(side)
  double inv_texel;
  double tex_offset;    // side / 2: plane origin at the texture centre
  // Bounding box of the patch's image in normalised coordinates (x, y); rays outside it cannot
  // hit the patch. Infinite when a corner is not in front of the camera.
  double x_lo, x_hi, y_lo, y_hi;
};

// The projection of a convex planar patch entirely in front of the camera lies inside the
// bounding box of its projected corners (a disc inside its bounding square).
void image_bounds(const TexturedPlane& p, const Eigen::Matrix3d& R, const Eigen::Vector3d& o,
                  PlaneInCamera& c) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  c.x_lo = -inf;
  c.x_hi = inf;
  c.y_lo = -inf;
  c.y_hi = inf;
  const double hv = p.shape == Shape::Disc ? p.half_u : p.half_v;
  double x_lo = inf;
  double x_hi = -inf;
  double y_lo = inf;
  double y_hi = -inf;
  for (const double su : {-p.half_u, p.half_u}) {
    for (const double sv : {-hv, hv}) {
      const Eigen::Vector3d q =
          R.transpose() * (p.origin_root + su * p.axis_u_root + sv * p.axis_v_root - o);
      if (!(q.z() > 1e-3)) {
        return;
      }
      x_lo = std::min(x_lo, q.x() / q.z());
      x_hi = std::max(x_hi, q.x() / q.z());
      y_lo = std::min(y_lo, q.y() / q.z());
      y_hi = std::max(y_hi, q.y() / q.z());
    }
  }
  constexpr double margin = 1e-6;
  c.x_lo = x_lo - margin;
  c.x_hi = x_hi + margin;
  c.y_lo = y_lo - margin;
  c.y_hi = y_hi + margin;
}

std::vector<PlaneInCamera> planes_in_camera(const Scene& scene, const Eigen::Matrix4d& H) {
  const Eigen::Matrix3d R = H.block<3, 3>(0, 0);
  const Eigen::Vector3d o = H.block<3, 1>(0, 3);
  std::vector<PlaneInCamera> out;
  out.reserve(scene.planes().size());
  for (const TexturedPlane& p : scene.planes()) {
    const Eigen::Vector3d n = p.axis_u_root.cross(p.axis_v_root);
    const Eigen::Vector3d nc = R.transpose() * n;
    const Eigen::Vector3d bu = R.transpose() * p.axis_u_root;
    const Eigen::Vector3d bv = R.transpose() * p.axis_v_root;
    PlaneInCamera c{};
    c.nx = nc.x();
    c.ny = nc.y();
    c.nz = nc.z();
    c.num = n.dot(p.origin_root - o);
    c.bux = bu.x();
    c.buy = bu.y();
    c.buz = bu.z();
    c.ou = p.axis_u_root.dot(o - p.origin_root);
    c.bvx = bv.x();
    c.bvy = bv.y();
    c.bvz = bv.z();
    c.ov = p.axis_v_root.dot(o - p.origin_root);
    c.half_u = p.half_u;
    c.half_v = p.half_v;
    c.radius2 = p.half_u * p.half_u;
    c.disc = p.shape == Shape::Disc;
    c.hole = p.has_hole;
    c.hole_u0 = p.hole_centre_u - p.hole_half_u;
    c.hole_u1 = p.hole_centre_u + p.hole_half_u;
    c.hole_v0 = p.hole_centre_v - p.hole_half_v;
    c.hole_v1 = p.hole_centre_v + p.hole_half_v;
    c.tex = p.texture.ptr<float>(0);
    c.mask = p.texture.rows - 1;
    c.shift = 0;
    while ((1 << c.shift) < p.texture.rows) {
      ++c.shift;
    }
    c.inv_texel = 1.0 / p.texel_m;
    c.tex_offset = 0.5 * static_cast<double>(p.texture.rows);
    image_bounds(p, R, o, c);
    out.push_back(c);
  }
  return out;
}

constexpr double kMinDepth = 1e-3;

// Nearest hit of the ray (x, y, 1). Returns the plane index or -1; fills depth and (su, sv).
inline int cast(const std::vector<PlaneInCamera>& planes, double x, double y, double& depth,
                double& su, double& sv) {
  int best = -1;
  double best_t = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(planes.size());
  for (int i = 0; i < n; ++i) {
    const PlaneInCamera& p = planes[static_cast<std::size_t>(i)];
    if (x < p.x_lo || x > p.x_hi || y < p.y_lo || y > p.y_hi) {
      continue;
    }
    const double den = p.nx * x + p.ny * y + p.nz;
    if (den == 0.0) {
      continue;
    }
    const double t = p.num / den;
    if (!(t > kMinDepth) || !(t < best_t)) {
      continue;
    }
    const double u = p.ou + t * (p.bux * x + p.buy * y + p.buz);
    const double v = p.ov + t * (p.bvx * x + p.bvy * y + p.bvz);
    if (p.disc) {
      if (u * u + v * v > p.radius2) {
        continue;
      }
    } else if (std::abs(u) > p.half_u || std::abs(v) > p.half_v) {
      continue;
    }
    if (p.hole && u > p.hole_u0 && u < p.hole_u1 && v > p.hole_v0 && v < p.hole_v1) {
      continue;
    }
    best = i;
    best_t = t;
    su = u;
    sv = v;
  }
  depth = best_t;
  return best;
}

// Bilinear lookup in a periodic power-of-two texture.
inline double sample(const PlaneInCamera& p, double su, double sv) {
  const double tx = su * p.inv_texel + p.tex_offset;
  const double ty = sv * p.inv_texel + p.tex_offset;
  const double fx0 = std::floor(tx);
  const double fy0 = std::floor(ty);
  const double ax = tx - fx0;
  const double ay = ty - fy0;
  const auto ix = static_cast<std::int64_t>(fx0);
  const auto iy = static_cast<std::int64_t>(fy0);
  const std::int64_t c0 = ix & p.mask;
  const std::int64_t c1 = (ix + 1) & p.mask;
  const std::int64_t r0 = (iy & p.mask) << p.shift;
  const std::int64_t r1 = ((iy + 1) & p.mask) << p.shift;
  const double t00 = static_cast<double>(p.tex[r0 + c0]);
  const double t01 = static_cast<double>(p.tex[r0 + c1]);
  const double t10 = static_cast<double>(p.tex[r1 + c0]);
  const double t11 = static_cast<double>(p.tex[r1 + c1]);
  const double top = t00 + ax * (t01 - t00);
  const double bottom = t10 + ax * (t11 - t10);
  return top + ay * (bottom - top);
}

}  // namespace

void Camera::render(const Eigen::Matrix4d& H_root_cam, cv::Mat& out) const {
  // A buffer shared with another cv::Mat (after `prev = next;`) is not written into: the caller's
  // previous frame would change under it.
  if (out.u != nullptr && out.u->refcount > 1) {
    out.release();
  }
  out.create(k_.height, k_.width, CV_8UC1);
  const std::vector<PlaneInCamera> planes = planes_in_camera(scene_, H_root_cam);
  const int s = supersample_;
  const double inv_s = 1.0 / static_cast<double>(s);
  const double inv_s2 = inv_s * inv_s;
  const double background = scene_.background;
  const Intrinsics k = k_;
  cv::parallel_for_(cv::Range(0, k.height), [&](const cv::Range& rows) {
    std::vector<double> xs(static_cast<std::size_t>(k.width * s));
    for (int c = 0; c < k.width * s; ++c) {
      const double u = static_cast<double>(c / s) + (static_cast<double>(c % s) + 0.5) * inv_s - 0.5;
      xs[static_cast<std::size_t>(c)] = (u - k.cx) / k.fx;
    }
    std::vector<double> acc(static_cast<std::size_t>(k.width));
    for (int r = rows.start; r < rows.end; ++r) {
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int sy = 0; sy < s; ++sy) {
        const double v = static_cast<double>(r) + (static_cast<double>(sy) + 0.5) * inv_s - 0.5;
        const double y = (v - k.cy) / k.fy;
        for (int c = 0; c < k.width * s; ++c) {
          double depth = 0.0;
          double su = 0.0;
          double sv = 0.0;
          const int hit = cast(planes, xs[static_cast<std::size_t>(c)], y, depth, su, sv);
          const double g =
              hit < 0 ? background : sample(planes[static_cast<std::size_t>(hit)], su, sv);
          acc[static_cast<std::size_t>(c / s)] += g;
        }
      }
      auto* row = out.ptr<std::uint8_t>(r);
      for (int c = 0; c < k.width; ++c) {
        row[c] = cv::saturate_cast<std::uint8_t>(acc[static_cast<std::size_t>(c)] * inv_s2);
      }
    }
  });
}

void Camera::render_depth(const Eigen::Matrix4d& H_root_cam, cv::Mat& depth,
                          cv::Mat& plane_index) const {
  depth.create(k_.height, k_.width, CV_32FC1);
  plane_index.create(k_.height, k_.width, CV_8UC1);
  const std::vector<PlaneInCamera> planes = planes_in_camera(scene_, H_root_cam);
  for (int r = 0; r < k_.height; ++r) {
    const double y = (static_cast<double>(r) - k_.cy) / k_.fy;
    auto* drow = depth.ptr<float>(r);
    auto* irow = plane_index.ptr<std::uint8_t>(r);
    for (int c = 0; c < k_.width; ++c) {
      const double x = (static_cast<double>(c) - k_.cx) / k_.fx;
      double t = 0.0;
      double su = 0.0;
      double sv = 0.0;
      const int hit = cast(planes, x, y, t, su, sv);
      drow[c] = hit < 0 ? 0.0F : static_cast<float>(t);
      irow[c] = hit < 0 || hit > 254 ? std::uint8_t{255} : static_cast<std::uint8_t>(hit);
    }
  }
}

bool Camera::project(const Eigen::Matrix4d& H_root_cam, const Eigen::Vector3d& p_root,
                     Eigen::Vector2d& uv) const {
  const Eigen::Matrix3d R = H_root_cam.block<3, 3>(0, 0);
  const Eigen::Vector3d p_cam = R.transpose() * (p_root - H_root_cam.block<3, 1>(0, 3));
  if (!(p_cam.z() > 1e-9)) {
    return false;
  }
  uv.x() = k_.fx * p_cam.x() / p_cam.z() + k_.cx;
  uv.y() = k_.fy * p_cam.y() / p_cam.z() + k_.cy;
  return true;
}

void add_sensor_noise(cv::Mat& grey, double sigma, cv::RNG& rng) {
  if (grey.type() != CV_8UC1 || !(sigma >= 0.0)) {
    throw std::invalid_argument("add_sensor_noise: CV_8UC1 image and sigma >= 0 required");
  }
  if (sigma == 0.0) {
    return;
  }
  cv::Mat noise(grey.size(), CV_32FC1);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat sum;
  grey.convertTo(sum, CV_32FC1);
  sum += noise;
  sum.convertTo(grey, CV_8UC1);  // rounds and saturates
}

}  // namespace gazestab::camera
