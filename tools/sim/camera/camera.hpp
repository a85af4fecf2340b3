// A pinhole camera that ray-casts a Scene: 8-bit grey images of the iCub's left eye.
// Tools/experiments code: render() allocates its output on first use and runs on OpenCV's thread
// pool (cv::parallel_for_); it is not real-time safe.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include "camera/scene.hpp"

namespace gazestab::camera {

/// Pinhole intrinsics, no distortion. Defaults: iCub_SIM's 320x240 (icub-head-kinematics.md §6).
/// Pixel (u, v) has its centre at integer (u, v); u grows to the right, v downward.
struct Intrinsics {
  int width = 320;
  int height = 240;
  double fx = 257.34;
  double fy = 257.34;
  double cx = 160.0;
  double cy = 120.0;
};

/// The left eye's pose at q = 0 (iCub v2, from gazestab-kin): optical centre
/// (-0.0564, -0.034, 0.34685) m; camera axes x = +y_root, y = -z_root, z = -x_root.
Eigen::Matrix4d nominal_left_eye_pose();

/// Renders the scene as seen from a camera frame H_root_cam (z forward along the optical axis,
/// x right, y down; the pose of the camera frame in the root frame).
/// Projection (icub-head-kinematics.md §6): x_cam = H_root_cam^-1 x_root, [u v 1] ~ K x_cam.
/// Each pixel is the mean of supersample x supersample rays on a regular sub-pixel grid; each ray
/// takes the nearest patch it hits (depth > 1 mm) and samples that patch's texture bilinearly.
class Camera {
 public:
  /// Throws std::invalid_argument on a non-positive size or focal length, or supersample
  /// outside [1, 8].
  explicit Camera(Scene scene, const Intrinsics& intrinsics = {}, int supersample = 2);

  /// \param[in]  H_root_cam  rigid transform (rotation part orthonormal; not checked)
  /// \param[out] out         CV_8UC1, height x width; its buffer is reused when it has the right
  ///                         size and type and no other cv::Mat shares it (so `prev = next;
  ///                         render(H, next);` leaves prev intact), else reallocated
  void render(const Eigen::Matrix4d& H_root_cam, cv::Mat& out) const;

  /// Ground truth for the pixel-centre rays.
  /// \param[out] depth        CV_32FC1: z of the hit in the camera frame [m], 0 where nothing is hit
  /// \param[out] plane_index  CV_8UC1: index into scene().planes() of the hit, 255 where none
  void render_depth(const Eigen::Matrix4d& H_root_cam, cv::Mat& depth, cv::Mat& plane_index) const;

  /// Projects a root-frame point. Returns false when it is not in front of the camera
  /// (z_cam <= 1e-9); `uv` may then be anything.
  bool project(const Eigen::Matrix4d& H_root_cam, const Eigen::Vector3d& p_root,
               Eigen::Vector2d& uv) const;

  [[nodiscard]] const Intrinsics& intrinsics() const { return k_; }
  [[nodiscard]] const Scene& scene() const { return scene_; }
  [[nodiscard]] int supersample() const { return supersample_; }

 private:
  Scene scene_;
  Intrinsics k_;
  int supersample_;
};

/// Sensor noise: adds independent zero-mean Gaussian noise of `sigma` grey levels to every pixel
/// of a CV_8UC1 image (rounded and saturated). Deterministic for the state of `rng`.
/// Throws std::invalid_argument for another type or a negative sigma.
void add_sensor_noise(cv::Mat& grey, double sigma, cv::RNG& rng);

}  // namespace gazestab::camera
