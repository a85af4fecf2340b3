// The evaluation metric: dense Farneback optical flow between consecutive frames of the left
// camera, reduced to one number per frame pair (px/frame), in two variants:
//   * optfl_paper   – the paper's eq 17: mean |of(u,v)| over the image less a 20-px border;
//   * optfl_authors – the authors' gazeEvaluator (alecive/gaze-stabilization): 4x3 box blur,
//                     Farneback(0.5, 5, 9, 5, 7, 1.5, 0), a 7-px grid inside a 50-px border,
//                     mean of the vectors longer than 0.1 px.
// Tools/experiments code: allocates, not real-time safe.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace gazestab::camera {

/// Arguments of cv::calcOpticalFlowFarneback, in its order.
struct FarnebackParams {
  double pyr_scale;
  int levels;
  int winsize;
  int iterations;
  int poly_n;
  double poly_sigma;
  int flags;
};

/// For optfl_paper. The paper does not state its Farneback parameters; these are the ones of
/// OpenCV's own sample (samples/cpp/fback.cpp): pyr_scale 0.5, levels 3, winsize 15,
/// iterations 3, poly_n 5, poly_sigma 1.2, flags 0.
inline constexpr FarnebackParams kPaperFarneback{0.5, 3, 15, 3, 5, 1.2, 0};
/// The authors' evaluator (gazeEvaluatorThread.cpp): 0.5, 5, 9, 5, 7, 1.5, 0.
inline constexpr FarnebackParams kAuthorsFarneback{0.5, 5, 9, 5, 7, 1.5, 0};

/// Border and sampling of eq 17.
inline constexpr int kPaperBorderPx = 20;
/// The authors' evaluator: border, grid step, and the magnitude a vector must exceed to count.
inline constexpr int kAuthorsBorderPx = 50;
inline constexpr int kAuthorsGridPx = 7;
inline constexpr double kAuthorsMinMagnitudePx = 0.1;

/// Dense flow from prev to next (next(x + flow(x)) ~ prev(x)).
/// \param[in]  prev, next  CV_8UC1 (CV_8UC3 BGR is converted to grey), same size, >= 16x16
/// \param[out] flow        CV_32FC2, same size [px/frame]
/// Throws std::invalid_argument on bad inputs.
void flow_paper(const cv::Mat& prev, const cv::Mat& next, cv::Mat& flow);
/// As flow_paper, but first box-blurs both frames with cv::blur(Size(4, 3)) (width 4, height 3,
/// as the authors' cv::boxFilter) and uses kAuthorsFarneback.
void flow_authors(const cv::Mat& prev, const cv::Mat& next, cv::Mat& flow);

/// Eq 17: optFl = 1/((W-40)(H-40)) * sum over u in [20, W-20), v in [20, H-20) of |flow(u,v)|.
/// (The paper writes the sums from 20 to W-20 inclusive with the (W-40)(H-40) normaliser; we
/// take the (W-40)(H-40) pixels the normaliser counts.) Throws if the image is <= 40 px.
double optfl_paper_from_flow(const cv::Mat& flow);
/// The authors' reduction: rows v = 50, 57, ... < H-50, columns u = 50, 57, ... < W-50; mean of
/// |flow| over the samples with |flow| > 0.1 px; 0 when there is none (the authors then
/// published nothing). Throws if the image is <= 100 px.
double optfl_authors_from_flow(const cv::Mat& flow);

/// flow_paper + optfl_paper_from_flow [px/frame].
double optfl_paper(const cv::Mat& prev, const cv::Mat& next);
/// flow_authors + optfl_authors_from_flow [px/frame].
double optfl_authors(const cv::Mat& prev, const cv::Mat& next);

/// How draw_flow draws (the paper's figures 4-5: blue arrows, one pixel in five).
struct FlowDrawing {
  int step = 5;               ///< one arrow every `step` pixels in u and v
  double scale = 3.0;         ///< arrow length = scale * |flow| (sub-pixel flows are invisible at 1)
  int upscale = 2;            ///< the output image is `upscale` times the frame size
  double min_magnitude = 0.0; ///< arrows shorter than this (px, before scaling) are skipped
  cv::Scalar colour{255, 0, 0};  ///< BGR: blue
};

/// Draws `image` (CV_8UC1 or CV_8UC3) in colour with the flow field's arrows on top.
/// \param[out] out  CV_8UC3 BGR, (upscale*H) x (upscale*W)
void draw_flow(const cv::Mat& image, const cv::Mat& flow, cv::Mat& out,
               const FlowDrawing& style = {});
/// draw_flow, then cv::imwrite to `png_path`. Returns imwrite's result (false on failure).
bool save_flow_png(const std::string& png_path, const cv::Mat& image, const cv::Mat& flow,
                   const FlowDrawing& style = {});

}  // namespace gazestab::camera
