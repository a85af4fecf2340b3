#include "camera/optical_flow.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <cmath>
#include <stdexcept>

namespace gazestab::camera {

namespace {

cv::Mat as_grey(const cv::Mat& image) {
  if (image.type() == CV_8UC1) {
    return image;
  }
  if (image.type() == CV_8UC3) {
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    return grey;
  }
  throw std::invalid_argument("optical flow: frames must be CV_8UC1 or CV_8UC3");
}

void check_pair(const cv::Mat& prev, const cv::Mat& next) {
  if (prev.empty() || next.empty() || prev.size() != next.size() || prev.rows < 16 ||
      prev.cols < 16) {
    throw std::invalid_argument("optical flow: frames must be non-empty, >= 16x16, same size");
  }
}

void farneback(const cv::Mat& prev, const cv::Mat& next, cv::Mat& flow,
               const FarnebackParams& p) {
  cv::calcOpticalFlowFarneback(prev, next, flow, p.pyr_scale, p.levels, p.winsize, p.iterations,
                               p.poly_n, p.poly_sigma, p.flags);
}

void check_flow(const cv::Mat& flow, int min_side) {
  if (flow.type() != CV_32FC2 || flow.rows <= min_side || flow.cols <= min_side) {
    throw std::invalid_argument("optical flow: flow must be CV_32FC2 and larger than the border");
  }
}

}  // namespace

void flow_paper(const cv::Mat& prev, const cv::Mat& next, cv::Mat& flow) {
  check_pair(prev, next);
  farneback(as_grey(prev), as_grey(next), flow, kPaperFarneback);
}

void flow_authors(const cv::Mat& prev, const cv::Mat& next, cv::Mat& flow) {
  check_pair(prev, next);
  cv::Mat prev_blurred;
  cv::Mat next_blurred;
  cv::blur(as_grey(prev), prev_blurred, cv::Size(4, 3));
  cv::blur(as_grey(next), next_blurred, cv::Size(4, 3));
  farneback(prev_blurred, next_blurred, flow, kAuthorsFarneback);
}

double optfl_paper_from_flow(const cv::Mat& flow) {
  check_flow(flow, 2 * kPaperBorderPx);
  double sum = 0.0;
  for (int v = kPaperBorderPx; v < flow.rows - kPaperBorderPx; ++v) {
    const auto* row = flow.ptr<cv::Vec2f>(v);
    for (int u = kPaperBorderPx; u < flow.cols - kPaperBorderPx; ++u) {
      sum += std::hypot(static_cast<double>(row[u][0]), static_cast<double>(row[u][1]));
    }
  }
  const double n = static_cast<double>(flow.rows - 2 * kPaperBorderPx) *
                   static_cast<double>(flow.cols - 2 * kPaperBorderPx);
  return sum / n;
}

double optfl_authors_from_flow(const cv::Mat& flow) {
  check_flow(flow, 2 * kAuthorsBorderPx);
  double sum = 0.0;
  int count = 0;
  for (int v = kAuthorsBorderPx; v < flow.rows - kAuthorsBorderPx; v += kAuthorsGridPx) {
    const auto* row = flow.ptr<cv::Vec2f>(v);
    for (int u = kAuthorsBorderPx; u < flow.cols - kAuthorsBorderPx; u += kAuthorsGridPx) {
      const double m = std::hypot(static_cast<double>(row[u][0]), static_cast<double>(row[u][1]));
      if (m > kAuthorsMinMagnitudePx) {
        sum += m;
        ++count;
      }
    }
  }
  return count == 0 ? 0.0 : sum / static_cast<double>(count);
}

double optfl_paper(const cv::Mat& prev, const cv::Mat& next) {
  cv::Mat flow;
  flow_paper(prev, next, flow);
  return optfl_paper_from_flow(flow);
}

double optfl_authors(const cv::Mat& prev, const cv::Mat& next) {
  cv::Mat flow;
  flow_authors(prev, next, flow);
  return optfl_authors_from_flow(flow);
}

void draw_flow(const cv::Mat& image, const cv::Mat& flow, cv::Mat& out, const FlowDrawing& style) {
  if (flow.type() != CV_32FC2 || flow.size() != image.size() || style.step < 1 ||
      style.upscale < 1) {
    throw std::invalid_argument("draw_flow: flow must be CV_32FC2 of the image's size");
  }
  cv::Mat colour;
  if (image.type() == CV_8UC1) {
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  } else if (image.type() == CV_8UC3) {
    colour = image;
  } else {
    throw std::invalid_argument("draw_flow: image must be CV_8UC1 or CV_8UC3");
  }
  const double up = static_cast<double>(style.upscale);
  cv::resize(colour, out, cv::Size(), up, up, cv::INTER_NEAREST);
  // Arrow tails at pixel centres: pixel (u, v) covers [u*up, (u+1)*up) in the output.
  for (int v = 0; v < flow.rows; v += style.step) {
    const auto* row = flow.ptr<cv::Vec2f>(v);
    for (int u = 0; u < flow.cols; u += style.step) {
      const double fu = static_cast<double>(row[u][0]);
      const double fv = static_cast<double>(row[u][1]);
      if (std::hypot(fu, fv) < style.min_magnitude) {
        continue;
      }
      const cv::Point2d tail((static_cast<double>(u) + 0.5) * up - 0.5,
                             (static_cast<double>(v) + 0.5) * up - 0.5);
      const cv::Point2d head = tail + cv::Point2d(fu, fv) * (style.scale * up);
      constexpr int kShift = 4;  // sub-pixel drawing, 1/16 px
      constexpr double kOne = 1 << kShift;
      const cv::Point t(cvRound(tail.x * kOne), cvRound(tail.y * kOne));
      const cv::Point h(cvRound(head.x * kOne), cvRound(head.y * kOne));
      if (t == h) {
        cv::circle(out, t, 0, style.colour, 1, cv::LINE_AA, kShift);
      } else {
        cv::arrowedLine(out, t, h, style.colour, 1, cv::LINE_AA, kShift, 0.3);
      }
    }
  }
}

bool save_flow_png(const std::string& png_path, const cv::Mat& image, const cv::Mat& flow,
                   const FlowDrawing& style) {
  cv::Mat out;
  draw_flow(image, flow, out, style);
  return cv::imwrite(png_path, out);
}

}  // namespace gazestab::camera
