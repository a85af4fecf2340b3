// gazestab-render: renders the default scene from the left eye's q = 0 pose and from that pose
// moved by a small rotation/translation, and writes the pair and both metrics' flow fields.
//   gazestab-render --yaw-deg 0.5 --out /tmp/r
//   gazestab-render --move-mm 5 0 0 --seed 3 --noise 1.0 --out /tmp/r --bench 200
// Rotations are about the optical centre: yaw about z_root (+ turns left), pitch about y_root
// (+ looks up); --move-mm is in the camera frame (x right, y down, z forward).
// Writes DIR/frame0.png, DIR/frame1.png, DIR/flow_paper.png, DIR/flow_authors.png and prints
// optFl (eq 17) and the authors' variant in px/frame. Exit 1 if a file cannot be written, 2 on a
// refused argument.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>

#include <chrono>
#include <ctime>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "camera/camera.hpp"
#include "camera/optical_flow.hpp"
#include "camera/scene.hpp"
#include "common/cli.hpp"

int main(int argc, char** argv) {
  namespace cam = gazestab::camera;
  CLI::App app{"Render a frame pair of the simulated left camera and its optical flow.", "gazestab-render"};
  gazestab::cli::apply(app, "gazestab-render");
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  std::vector<double> move_mm{0.0, 0.0, 0.0};
  std::uint64_t seed = 1;
  int supersample = 2;
  int bench = 0;
  int threads = -1;
  double noise = 0.0;
  std::string out_dir;
  app.add_option("--yaw-deg", yaw_deg, "rotation about z_root between the frames, deg")
      ->check(gazestab::cli::finite_in(-180.0, 180.0, "deg"));
  app.add_option("--pitch-deg", pitch_deg, "rotation about y_root between the frames, deg")
      ->check(gazestab::cli::finite_in(-90.0, 90.0, "deg"));
  app.add_option("--move-mm", move_mm, "translation in the camera frame (x y z), mm")
      ->expected(3)
      ->allow_extra_args(false)
      ->check(gazestab::cli::finite());
  app.add_option("--seed", seed, "scene texture seed");
  app.add_option("--supersample", supersample, "rays per pixel side")->check(CLI::Range(1, 8));
  app.add_option("--bench", bench, "also time this many renders and report ms/frame");
  app.add_option("--noise", noise, "sensor noise added to each frame, grey levels (sigma)")
      ->check(gazestab::cli::finite_in(0.0, 255.0, "grey levels"));
  app.add_option("--threads", threads, "cv::setNumThreads (default: OpenCV's choice)");
  app.add_option("--out", out_dir, "output directory (created)")->required();
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;

  if (threads >= 0) {
    cv::setNumThreads(threads);
  }
  cam::DefaultSceneConfig config;
  config.seed = seed;
  const cam::Camera camera(cam::make_default_scene(config), cam::Intrinsics{}, supersample);

  const Eigen::Matrix4d h0 = cam::nominal_left_eye_pose();
  Eigen::Matrix4d h1 = h0;
  const double d2r = std::numbers::pi / 180.0;
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(yaw_deg * d2r, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(pitch_deg * d2r, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  h1.block<3, 3>(0, 0) = turn * h0.block<3, 3>(0, 0);
  h1.block<3, 1>(0, 3) +=
      h0.block<3, 3>(0, 0) * Eigen::Vector3d(move_mm[0], move_mm[1], move_mm[2]) * 1e-3;

  cv::Mat f0;
  cv::Mat f1;
  camera.render(h0, f0);
  camera.render(h1, f1);
  cv::RNG rng(seed);
  cam::add_sensor_noise(f0, noise, rng);
  cam::add_sensor_noise(f1, noise, rng);

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  const std::filesystem::path dir(out_dir);
  cv::Mat flow_p;
  cv::Mat flow_a;
  cam::flow_paper(f0, f1, flow_p);
  cam::flow_authors(f0, f1, flow_a);
  bool ok = cv::imwrite((dir / "frame0.png").string(), f0);
  ok = cv::imwrite((dir / "frame1.png").string(), f1) && ok;
  ok = cam::save_flow_png((dir / "flow_paper.png").string(), f1, flow_p) && ok;
  ok = cam::save_flow_png((dir / "flow_authors.png").string(), f1, flow_a) && ok;
  if (!ok) {
    std::fprintf(stderr, "gazestab-render: cannot write into %s\n", out_dir.c_str());
    return gazestab::cli::kExitFailure;
  }
  fmt::print("optfl_paper {:.4f} px/frame\noptfl_authors {:.4f} px/frame\n",
             cam::optfl_paper_from_flow(flow_p), cam::optfl_authors_from_flow(flow_a));
  if (bench > 0) {
    // Process CPU time (all threads), so a loaded machine does not inflate the numbers.
    struct clock {
      using duration = std::chrono::nanoseconds;
      static duration now() {
        timespec ts{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
        return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
      }
    };
    auto t0 = clock::now();
    for (int i = 0; i < bench; ++i) {
      camera.render(i % 2 == 0 ? h0 : h1, f1);
    }
    auto t1 = clock::now();
    for (int i = 0; i < bench; ++i) {
      cam::flow_paper(f0, f1, flow_p);
    }
    auto t2 = clock::now();
    for (int i = 0; i < bench; ++i) {
      cam::flow_authors(f0, f1, flow_a);
    }
    auto t3 = clock::now();
    const auto ms = [bench](clock::duration d) {
      return std::chrono::duration<double, std::milli>(d).count() / static_cast<double>(bench);
    };
    fmt::print("CPU time: render {:.2f} ms/frame (supersample {}), flow_paper {:.2f} ms, flow_authors {:.2f} ms\n",
               ms(t1 - t0), supersample, ms(t2 - t1), ms(t3 - t2));
  }
  return 0;
}
