// The simulated camera: geometry of the default scene, determinism, smoothness under sub-pixel
// motion, argument checks.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "camera/camera.hpp"
#include "camera/scene.hpp"

namespace cam = gazestab::camera;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Matrix4d yawed(const Eigen::Matrix4d& h, double rad) {
  Eigen::Matrix4d out = h;
  out.block<3, 3>(0, 0) =
      Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * h.block<3, 3>(0, 0);
  return out;
}

class CameraTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    camera_ = std::make_unique<cam::Camera>(cam::make_default_scene());
  }
  static void TearDownTestSuite() { camera_.reset(); }
  static std::unique_ptr<cam::Camera> camera_;
};
std::unique_ptr<cam::Camera> CameraTest::camera_;

}  // namespace

TEST_F(CameraTest, NominalPoseSeesWallAtCentreAndObjectsWhereProjected) {
  const Eigen::Matrix4d h = cam::nominal_left_eye_pose();
  cv::Mat depth;
  cv::Mat index;
  camera_->render_depth(h, depth, index);
  ASSERT_EQ(depth.size(), cv::Size(320, 240));
  // Optical axis along -x_root: the wall x = -1 is 1 - 0.0564 m ahead.
  EXPECT_EQ(index.at<std::uint8_t>(120, 160), 0);
  EXPECT_NEAR(depth.at<float>(120, 160), 1.0 - 0.0564, 1e-5);

  const auto& planes = camera_->scene().planes();
  ASSERT_EQ(planes.size(), 5U);
  for (std::size_t i = 1; i < planes.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(camera_->project(h, planes[i].origin_root, uv)) << planes[i].name;
    const int u = static_cast<int>(std::lround(uv.x()));
    const int v = static_cast<int>(std::lround(uv.y()));
    ASSERT_TRUE(u >= 0 && u < 320 && v >= 0 && v < 240) << planes[i].name << " at " << u << "," << v;
    EXPECT_EQ(index.at<std::uint8_t>(v, u), i) << planes[i].name;
    const double z = h.block<3, 1>(0, 3).x() - planes[i].origin_root.x();
    // (the rounded pixel is up to 0.5 px off the centre: on the tilted patch that changes z)
    const double tol = planes[i].name == "tilted-rect" ? 3e-3 : 1e-4;
    EXPECT_NEAR(depth.at<float>(v, u), z, tol) << planes[i].name;
  }
  // Right of the image is +y_root, the top is +z_root: the near rectangle (y = 0.10, z = 0.30)
  // is right of and below the centre.
  Eigen::Vector2d uv;
  ASSERT_TRUE(camera_->project(h, planes[1].origin_root, uv));
  EXPECT_GT(uv.x(), 160.0);
  EXPECT_GT(uv.y(), 120.0);
}

TEST_F(CameraTest, ImageIsTexturedWithoutSaturation) {
  cv::Mat img;
  camera_->render(cam::nominal_left_eye_pose(), img);
  ASSERT_EQ(img.type(), CV_8UC1);
  cv::Scalar mean;
  cv::Scalar sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(sd[0], 15.0);
  EXPECT_GT(mean[0], 80.0);
  EXPECT_LT(mean[0], 180.0);
  double lo = 0.0;
  double hi = 0.0;
  cv::minMaxLoc(img, &lo, &hi);
  EXPECT_GT(hi - lo, 100.0);
}

TEST_F(CameraTest, RenderDoesNotOverwriteASharedBuffer) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  cv::Mat next;
  camera_->render(h0, next);
  const cv::Mat copy = next.clone();
  const cv::Mat prev = next;  // shares the buffer
  camera_->render(yawed(h0, 1.0 * kDeg), next);
  EXPECT_EQ(cv::norm(prev, copy, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(next, copy, cv::NORM_L1), 0.0);
  // an unshared buffer of the right size is reused
  const std::uint8_t* data = next.data;
  camera_->render(h0, next);
  EXPECT_EQ(next.data, data);
}

TEST(CameraDeterminism, SameSeedSameImageOtherSeedOtherImage) {
  const Eigen::Matrix4d h = yawed(cam::nominal_left_eye_pose(), 3.0 * kDeg);
  cam::DefaultSceneConfig a;
  a.seed = 7;
  a.wall_texture_log2 = 9;
  cam::DefaultSceneConfig b = a;
  b.seed = 8;
  cv::Mat ia;
  cv::Mat ia2;
  cv::Mat ib;
  cam::Camera(cam::make_default_scene(a)).render(h, ia);
  cam::Camera(cam::make_default_scene(a)).render(h, ia2);
  cam::Camera(cam::make_default_scene(b)).render(h, ib);
  EXPECT_EQ(cv::norm(ia, ia2, cv::NORM_INF), 0.0);
  cv::Mat diff;
  cv::absdiff(ia, ib, diff);
  EXPECT_GT(cv::mean(diff)[0], 10.0);
}

// Band-limited and anti-aliased: the image changes linearly with a sub-pixel shift, so a shift
// of 0.1 px changes it about twice as much as one of 0.05 px (nearest-texel sampling or aliasing
// would break this).
TEST_F(CameraTest, SubPixelMotionChangesImageSmoothly) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const double px = 1.0 / 257.34;  // one pixel of yaw at the centre, rad
  cv::Mat i0;
  cv::Mat i1;
  cv::Mat i2;
  cv::Mat i0f;
  cv::Mat i1f;
  cv::Mat i2f;
  camera_->render(h0, i0);
  camera_->render(yawed(h0, 0.25 * px), i1);
  camera_->render(yawed(h0, 0.5 * px), i2);
  i0.convertTo(i0f, CV_64F);
  i1.convertTo(i1f, CV_64F);
  i2.convertTo(i2f, CV_64F);
  const double d1 = cv::norm(i1f, i0f, cv::NORM_L1);
  const double d2 = cv::norm(i2f, i0f, cv::NORM_L1);
  ASSERT_GT(d1, 0.0);
  EXPECT_GT(d2 / d1, 1.7);
  EXPECT_LT(d2 / d1, 2.3);
  // Pixel by pixel too: the two successive quarter-pixel steps change each pixel alike
  // (sampling the nearest texel, a pixel would jump in one step and not in the other).
  const cv::Mat step1 = i1f - i0f;
  const cv::Mat step2 = i2f - i1f;
  const double unevenness = cv::norm(step2 - step1, cv::NORM_L2) / cv::norm(step2 + step1, cv::NORM_L2);
  RecordProperty("unevenness", std::to_string(unevenness));
  EXPECT_LT(unevenness, 0.5);  // ~0.3 here, mostly 8-bit rounding; ~0.85 with nearest texels
  // and neighbouring pixels are correlated (features span more than a pixel)
  cv::Mat gx;
  cv::Sobel(i0f, gx, CV_64F, 1, 0, 1);
  cv::Scalar m;
  cv::Scalar sd;
  cv::meanStdDev(i0f, m, sd);
  cv::Scalar gm;
  cv::Scalar gsd;
  cv::meanStdDev(gx, gm, gsd);
  EXPECT_LT(gsd[0], 1.2 * sd[0]);
}

TEST(CameraArguments, RejectsBadInputs) {
  cam::TexturedPlane p;
  p.texture = cam::make_texture(1, cam::TextureSpec{.size_log2 = 4});
  cam::Scene s;
  s.add(p);
  EXPECT_EQ(s.planes().size(), 1U);
  cam::TexturedPlane skew = p;
  skew.axis_v_root = Eigen::Vector3d(0.0, 0.1, 1.0).normalized();
  EXPECT_THROW(s.add(skew), std::invalid_argument);
  cam::TexturedPlane odd = p;
  odd.texture = cv::Mat(12, 12, CV_32FC1, cv::Scalar(0));
  EXPECT_THROW(s.add(odd), std::invalid_argument);
  EXPECT_THROW(cam::make_texture(1, cam::TextureSpec{.finest_wavelength_texels = 1.0}),
               std::invalid_argument);
  EXPECT_THROW(cam::Camera(s, cam::Intrinsics{}, 0), std::invalid_argument);
  EXPECT_THROW(cam::Camera(s, cam::Intrinsics{.width = 0}), std::invalid_argument);
}

TEST(CameraTexture, BandLimitedMeanAndSpread) {
  const cv::Mat t = cam::make_texture(42, cam::TextureSpec{.size_log2 = 8});
  ASSERT_EQ(t.type(), CV_32FC1);
  ASSERT_EQ(t.rows, 256);
  cv::Scalar m;
  cv::Scalar sd;
  cv::meanStdDev(t, m, sd);
  EXPECT_NEAR(m[0], 128.0, 2.0);
  EXPECT_NEAR(sd[0], 40.0, 2.0);
  // Nothing near the texel Nyquist frequency: the energy of the second difference is small
  // compared with the variance (white noise would give 6x the variance).
  cv::Mat d2;
  cv::Mat k = (cv::Mat_<float>(1, 3) << 1.0F, -2.0F, 1.0F);
  cv::filter2D(t, d2, CV_32F, k, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT_101);
  cv::Scalar dm;
  cv::Scalar dsd;
  cv::meanStdDev(d2, dm, dsd);
  EXPECT_LT(dsd[0] * dsd[0], 0.5 * sd[0] * sd[0]);
}
