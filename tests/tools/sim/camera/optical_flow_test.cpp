// The optical-flow metrics on rendered frame pairs: static floor, pure rotation against the
// analytic motion field, monotonicity, the radial field of a forward translation, parallax of
// the near patch, drawing.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera/camera.hpp"
#include "camera/optical_flow.hpp"
#include "camera/scene.hpp"

namespace cam = gazestab::camera;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kFx = 257.34;

Eigen::Matrix4d rotated(const Eigen::Matrix4d& h, const Eigen::Vector3d& axis_root, double rad) {
  Eigen::Matrix4d out = h;
  out.block<3, 3>(0, 0) =
      Eigen::AngleAxisd(rad, axis_root).toRotationMatrix() * h.block<3, 3>(0, 0);
  return out;
}

Eigen::Matrix4d moved(const Eigen::Matrix4d& h, const Eigen::Vector3d& t_cam) {
  Eigen::Matrix4d out = h;
  out.block<3, 1>(0, 3) += h.block<3, 3>(0, 0) * t_cam;
  return out;
}

// Exact image motion of a pure rotation about the optical centre, at pixel (u, v) of frame 0.
Eigen::Vector2d rotation_flow(const cam::Intrinsics& k, const Eigen::Matrix4d& h0,
                              const Eigen::Matrix4d& h1, double u, double v) {
  const Eigen::Vector3d d0((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
  const Eigen::Vector3d d1 = h1.block<3, 3>(0, 0).transpose() * h0.block<3, 3>(0, 0) * d0;
  return {k.fx * d1.x() / d1.z() + k.cx - u, k.fy * d1.y() / d1.z() + k.cy - v};
}

double expected_paper(const cam::Intrinsics& k, const Eigen::Matrix4d& h0,
                      const Eigen::Matrix4d& h1) {
  double sum = 0.0;
  int n = 0;
  for (int v = 20; v < k.height - 20; ++v) {
    for (int u = 20; u < k.width - 20; ++u) {
      sum += rotation_flow(k, h0, h1, u, v).norm();
      ++n;
    }
  }
  return sum / n;
}

double expected_authors(const cam::Intrinsics& k, const Eigen::Matrix4d& h0,
                        const Eigen::Matrix4d& h1) {
  double sum = 0.0;
  int n = 0;
  for (int v = 50; v < k.height - 50; v += 7) {
    for (int u = 50; u < k.width - 50; u += 7) {
      const double m = rotation_flow(k, h0, h1, u, v).norm();
      if (m > 0.1) {
        sum += m;
        ++n;
      }
    }
  }
  return n == 0 ? 0.0 : sum / n;
}

// Mean flow vector over a square window centred on (cu, cv).
cv::Vec2d window_mean(const cv::Mat& flow, int cu, int cv, int half) {
  const cv::Scalar m = cv::mean(flow(cv::Rect(cu - half, cv - half, 2 * half + 1, 2 * half + 1)));
  return {m[0], m[1]};
}

class OpticalFlowTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    camera_ = std::make_unique<cam::Camera>(cam::make_default_scene());
  }
  static void TearDownTestSuite() { camera_.reset(); }
  static cv::Mat render(const Eigen::Matrix4d& h) {
    cv::Mat img;
    camera_->render(h, img);
    return img;
  }
  static std::unique_ptr<cam::Camera> camera_;
};
std::unique_ptr<cam::Camera> OpticalFlowTest::camera_;

}  // namespace

TEST_F(OpticalFlowTest, StaticCameraGivesNoFlow) {
  const Eigen::Matrix4d h = rotated(cam::nominal_left_eye_pose(), Eigen::Vector3d::UnitZ(), 0.1);
  const cv::Mat a = render(h);
  const cv::Mat b = render(h);
  EXPECT_LT(cam::optfl_paper(a, b), 0.05);
  EXPECT_LT(cam::optfl_authors(a, b), 0.05);
}

// Sensor noise of 1 grey level keeps the static floor low and leaves a 0.2 deg yaw's reading
// within 5 %; noise draws are reproducible.
TEST_F(OpticalFlowTest, SensorNoiseFloorIsSmall) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const cv::Mat clean0 = render(h0);
  const cv::Mat clean1 = render(rotated(h0, Eigen::Vector3d::UnitZ(), 0.2 * kDeg));
  cv::RNG rng(5);
  cv::Mat a = clean0.clone();
  cv::Mat b = clean0.clone();
  cv::Mat c = clean1.clone();
  cam::add_sensor_noise(a, 1.0, rng);
  cam::add_sensor_noise(b, 1.0, rng);
  cam::add_sensor_noise(c, 1.0, rng);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0.0);
  EXPECT_LT(cam::optfl_paper(a, b), 0.05);
  EXPECT_LT(cam::optfl_authors(a, b), 0.05);
  const double clean_p = cam::optfl_paper(clean0, clean1);
  const double clean_a = cam::optfl_authors(clean0, clean1);
  EXPECT_NEAR(cam::optfl_paper(a, c), clean_p, 0.05 * clean_p);
  EXPECT_NEAR(cam::optfl_authors(a, c), clean_a, 0.05 * clean_a);

  cv::RNG r1(9);
  cv::RNG r2(9);
  cv::Mat n1 = clean0.clone();
  cv::Mat n2 = clean0.clone();
  cam::add_sensor_noise(n1, 2.0, r1);
  cam::add_sensor_noise(n2, 2.0, r2);
  EXPECT_EQ(cv::norm(n1, n2, cv::NORM_INF), 0.0);
  cv::Mat f32(4, 4, CV_32FC1);
  EXPECT_THROW(cam::add_sensor_noise(f32, 1.0, r1), std::invalid_argument);
}

TEST_F(OpticalFlowTest, YawStepMatchesAnalyticRotationFlow) {
  const cam::Intrinsics& k = camera_->intrinsics();
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const double delta = 0.2 * kDeg;
  // +yaw about z_root turns the camera left: the scene moves right (+u) in the image.
  const Eigen::Matrix4d h1 = rotated(h0, Eigen::Vector3d::UnitZ(), delta);
  const cv::Mat a = render(h0);
  const cv::Mat b = render(h1);
  const double centre = kFx * std::tan(delta);  // 0.898 px

  cv::Mat fp;
  cv::Mat fa;
  cam::flow_paper(a, b, fp);
  cam::flow_authors(a, b, fa);
  for (const cv::Mat* f : {&fp, &fa}) {
    const cv::Vec2d c = window_mean(*f, 160, 120, 15);
    EXPECT_NEAR(c[0], centre, 0.10 * centre);
    EXPECT_NEAR(c[1], 0.0, 0.05 * centre);
  }
  const double ep = expected_paper(k, h0, h1);
  const double ea = expected_authors(k, h0, h1);
  const double mp = cam::optfl_paper_from_flow(fp);
  const double ma = cam::optfl_authors_from_flow(fa);
  EXPECT_NEAR(mp, ep, 0.15 * ep);
  EXPECT_NEAR(ma, ea, 0.15 * ea);
  // and both are about fx * delta, the centre's flow
  EXPECT_NEAR(mp, centre, 0.15 * centre);
  EXPECT_NEAR(ma, centre, 0.15 * centre);
  RecordProperty("optfl_paper_0.2deg", std::to_string(mp));
  RecordProperty("optfl_authors_0.2deg", std::to_string(ma));
}

TEST_F(OpticalFlowTest, PitchStepMovesImageVertically) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const double delta = 0.3 * kDeg;
  // +rotation about y_root tilts the optical axis up: the scene moves down (+v).
  const cv::Mat a = render(h0);
  const cv::Mat b = render(rotated(h0, Eigen::Vector3d::UnitY(), delta));
  cv::Mat f;
  cam::flow_paper(a, b, f);
  const cv::Vec2d c = window_mean(f, 160, 120, 15);
  EXPECT_NEAR(c[1], kFx * std::tan(delta), 0.1 * kFx * delta);
  EXPECT_NEAR(c[0], 0.0, 0.05 * kFx * delta);
}

TEST_F(OpticalFlowTest, FlowGrowsMonotonicallyWithRotationStep) {
  const Eigen::Matrix4d h0 = rotated(cam::nominal_left_eye_pose(), Eigen::Vector3d::UnitY(),
                                     2.0 * kDeg);
  const cv::Mat a = render(h0);
  double last_p = 0.0;
  double last_a = 0.0;
  for (const double deg : {0.05, 0.1, 0.2, 0.4, 0.8, 1.6}) {
    const cv::Mat b = render(rotated(h0, Eigen::Vector3d::UnitZ(), deg * kDeg));
    const double p = cam::optfl_paper(a, b);
    const double q = cam::optfl_authors(a, b);
    EXPECT_GT(p, last_p * 1.3) << deg << " deg";
    EXPECT_GT(q, last_a * 1.3) << deg << " deg";
    last_p = p;
    last_a = q;
  }
  // 1.6 deg is 7.2 px at the centre
  EXPECT_GT(last_p, 6.0);
  EXPECT_GT(last_a, 6.0);
}

TEST_F(OpticalFlowTest, ForwardTranslationGivesRadialField) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const cv::Mat a = render(h0);
  const cv::Mat b = render(moved(h0, Eigen::Vector3d(0.0, 0.0, 0.02)));  // 2 cm forward
  cv::Mat f;
  cam::flow_paper(a, b, f);
  // Focus of expansion at the principal point.
  const cv::Vec2d c = window_mean(f, 160, 120, 10);
  EXPECT_LT(std::hypot(c[0], c[1]), 0.1);
  // Outward everywhere away from it, and growing with the radius.
  int outward = 0;
  int counted = 0;
  double inner = 0.0;
  double outer = 0.0;
  int n_inner = 0;
  int n_outer = 0;
  for (int v = 20; v < 220; v += 4) {
    for (int u = 20; u < 300; u += 4) {
      const double du = u - 160.0;
      const double dv = v - 120.0;
      const double r = std::hypot(du, dv);
      const cv::Vec2f fl = f.at<cv::Vec2f>(v, u);
      const double radial = (static_cast<double>(fl[0]) * du + static_cast<double>(fl[1]) * dv) / std::max(r, 1.0);
      if (r > 30.0) {
        ++counted;
        outward += radial > 0.0 ? 1 : 0;
      }
      if (r < 50.0) {
        inner += radial;
        ++n_inner;
      } else if (r > 100.0) {
        outer += radial;
        ++n_outer;
      }
    }
  }
  EXPECT_GT(static_cast<double>(outward) / counted, 0.95);
  EXPECT_GT(outer / n_outer, 2.0 * inner / n_inner);
  EXPECT_GT(outer / n_outer, 1.0);  // ~ r T / Z = 120 px * 0.02 / 0.94
}

TEST_F(OpticalFlowTest, SidewaysTranslationShowsParallaxOfNearPatch) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const double t = 0.005;  // 5 mm to the right
  const cv::Mat a = render(h0);
  const cv::Mat b = render(moved(h0, Eigen::Vector3d(t, 0.0, 0.0)));
  cv::Mat depth;
  cv::Mat index;
  camera_->render_depth(h0, depth, index);
  cv::Mat f;
  cam::flow_paper(a, b, f);

  // Interior (eroded) pixels of the near rectangle (plane 1) and of the wall (plane 0), inside
  // the eq 17 border.
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(17, 17));
  cv::Mat near_mask = index == 1;
  cv::Mat wall_mask = index == 0;
  cv::erode(near_mask, near_mask, kernel);
  cv::erode(wall_mask, wall_mask, kernel);
  const cv::Rect inner(20, 20, 280, 200);
  cv::Mat clip = cv::Mat::zeros(index.size(), CV_8UC1);
  clip(inner).setTo(255);
  near_mask &= clip;
  wall_mask &= clip;
  ASSERT_GT(cv::countNonZero(near_mask), 300);
  ASSERT_GT(cv::countNonZero(wall_mask), 3000);

  std::vector<cv::Mat> uv;
  cv::split(f, uv);
  const double near_u = cv::mean(uv[0], near_mask)[0];
  const double wall_u = cv::mean(uv[0], wall_mask)[0];
  // Camera right -> scene left: u flow = -fx t / Z.
  const double near_z = cv::mean(depth, near_mask)[0];
  const double wall_z = cv::mean(depth, wall_mask)[0];
  EXPECT_NEAR(near_u, -kFx * t / near_z, 0.2 * kFx * t / near_z);
  EXPECT_NEAR(wall_u, -kFx * t / wall_z, 0.2 * kFx * t / wall_z);
  EXPECT_GT(std::abs(near_u), 1.5 * std::abs(wall_u));
}

TEST_F(OpticalFlowTest, DrawsArrowsIntoPng) {
  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  const cv::Mat a = render(h0);
  const cv::Mat b = render(rotated(h0, Eigen::Vector3d::UnitZ(), 0.5 * kDeg));
  cv::Mat f;
  cam::flow_paper(a, b, f);
  cv::Mat drawing;
  cam::draw_flow(b, f, drawing);
  ASSERT_EQ(drawing.type(), CV_8UC3);
  ASSERT_EQ(drawing.size(), cv::Size(640, 480));
  // The grey image has B == G == R; the arrows are blue.
  std::vector<cv::Mat> bgr;
  cv::split(drawing, bgr);
  cv::Mat blue = (bgr[0] > bgr[1] + 60) & (bgr[0] > bgr[2] + 60);
  EXPECT_GT(cv::countNonZero(blue), 64 * 48);  // one arrow per 5 px, several pixels each

  const std::string path =
      (std::filesystem::path(::testing::TempDir()) / "gazestab_camera_flow.png").string();
  ASSERT_TRUE(cam::save_flow_png(path, b, f));
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  EXPECT_EQ(cv::norm(back, drawing, cv::NORM_INF), 0.0);
  std::filesystem::remove(path);
}

TEST(OpticalFlowArguments, RejectsBadInputs) {
  const cv::Mat a(240, 320, CV_8UC1, cv::Scalar(0));
  const cv::Mat small(120, 160, CV_8UC1, cv::Scalar(0));
  const cv::Mat wrong(240, 320, CV_16UC1, cv::Scalar(0));
  EXPECT_THROW(cam::optfl_paper(a, small), std::invalid_argument);
  EXPECT_THROW(cam::optfl_authors(a, wrong), std::invalid_argument);
  EXPECT_THROW(cam::optfl_paper_from_flow(cv::Mat(40, 40, CV_32FC2)), std::invalid_argument);
  EXPECT_THROW(cam::optfl_authors_from_flow(cv::Mat(240, 100, CV_32FC2)), std::invalid_argument);
  // A uniform image has no flow; the authors' threshold leaves nothing, which reads as 0.
  EXPECT_EQ(cam::optfl_authors(a, a), 0.0);
}

// The reductions on synthetic fields: exactly which pixels count.
TEST(OpticalFlowReduction, PaperAveragesInteriorPixelsOnly) {
  cv::Mat flow(240, 320, CV_32FC2, cv::Scalar(30.0, 40.0));  // |.| = 50 in the border
  flow(cv::Rect(20, 20, 280, 200)).setTo(cv::Scalar(3.0, 4.0));  // |.| = 5 inside
  EXPECT_NEAR(cam::optfl_paper_from_flow(flow), 5.0, 1e-9);
  // Raising one interior magnitude by 280*200 raises the mean by exactly 1.
  flow.at<cv::Vec2f>(20, 20) = cv::Vec2f(0.0F, 5.0F + 280.0F * 200.0F);
  EXPECT_NEAR(cam::optfl_paper_from_flow(flow), 6.0, 1e-6);
  flow.at<cv::Vec2f>(19, 20) = cv::Vec2f(1e6F, 0.0F);  // border: ignored
  flow.at<cv::Vec2f>(220, 20) = cv::Vec2f(1e6F, 0.0F);
  flow.at<cv::Vec2f>(20, 300) = cv::Vec2f(1e6F, 0.0F);
  EXPECT_NEAR(cam::optfl_paper_from_flow(flow), 6.0, 1e-6);
}

TEST(OpticalFlowReduction, AuthorsSampleGridAboveThreshold) {
  cv::Mat flow(240, 320, CV_32FC2, cv::Scalar(100.0, 0.0));  // off the grid: ignored
  int n = 0;
  for (int v = 50; v < 190; v += 7) {
    for (int u = 50; u < 270; u += 7) {
      // alternate 2 px and 0.05 px (below the 0.1 px threshold: not counted)
      flow.at<cv::Vec2f>(v, u) = (n++ % 2 == 0) ? cv::Vec2f(0.0F, 2.0F) : cv::Vec2f(0.05F, 0.0F);
    }
  }
  EXPECT_EQ(n, 20 * 32);
  EXPECT_NEAR(cam::optfl_authors_from_flow(flow), 2.0, 1e-9);
}
