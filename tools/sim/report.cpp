#include "report.hpp"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include "camera/optical_flow.hpp"

namespace gazestab::experiments {

namespace {

std::string json_number(double x, int decimals = 4) {
  if (!std::isfinite(x)) return "null";
  return fmt::format("{:.{}f}", x, decimals);
}

std::string control_label(stab::Law law) {
  switch (law) {
    case stab::Law::eyes_only: return "eyes only (3 DoF)";
    case stab::Law::decoupled: return "neck + eyes (6 DoF, decoupled)";
    case stab::Law::full: return "neck + eyes (6 DoF, full 6x6 law)";
  }
  return "unknown";
}

std::string source_label(est::Source s) {
  switch (s) {
    case est::Source::none: return "baseline";
    case est::Source::kff: return "kFF";
    case est::Source::ifb: return "iFB";
    case est::Source::fused: return "fused";
  }
  return "unknown";
}

cv::Scalar source_colour(est::Source s) {  // BGR
  switch (s) {
    case est::Source::none: return {200, 80, 0};     // blue (dashed)
    case est::Source::kff: return {40, 160, 40};     // green
    case est::Source::ifb: return {30, 30, 220};     // red
    case est::Source::fused: return {180, 40, 180};  // magenta
  }
  return {0, 0, 0};
}

struct Series {
  const ConditionResult* c;
  cv::Scalar colour;
  bool dashed;
  std::string label;
};

struct Panel {
  std::string title;
  std::vector<Series> series;
};

/// Round step for about `n` ticks over `range`.
double nice_step(double range, int n) {
  const double raw = range / n;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * mag >= raw) return m * mag;
  }
  return 10.0 * mag;
}

void draw_polyline(cv::Mat& img, const std::vector<cv::Point2d>& pts, const cv::Scalar& colour,
                   bool dashed, const cv::Rect& clip) {
  constexpr int kShift = 4;  // sub-pixel coordinates for smooth anti-aliased lines
  constexpr double kScale = 1 << kShift;
  const double dash_on = 6.0;
  const double dash_off = 4.0;
  double along = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    cv::Point2d a = pts[i - 1];
    cv::Point2d b = pts[i];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const double phase = std::fmod(along, dash_on + dash_off);
    along += len;
    if (dashed && phase > dash_on) continue;
    cv::Point ia(static_cast<int>(std::lround(a.x * kScale)), static_cast<int>(std::lround(a.y * kScale)));
    cv::Point ib(static_cast<int>(std::lround(b.x * kScale)), static_cast<int>(std::lround(b.y * kScale)));
    const cv::Rect clip_scaled(clip.x << kShift, clip.y << kShift, clip.width << kShift,
                               clip.height << kShift);
    if (!cv::clipLine(clip_scaled, ia, ib)) continue;
    cv::line(img, ia, ib, colour, 1, cv::LINE_AA, kShift);
  }
}

void draw_panel(cv::Mat& img, const cv::Rect& area, const Panel& panel, double t_max, double y_max,
                bool authors_metric) {
  const cv::Scalar black(0, 0, 0);
  const cv::Scalar grid(225, 225, 225);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const int left = 70;
  const int right = 20;
  const int top = 30;
  const int bottom = 45;
  const cv::Rect plot_area(area.x + left, area.y + top, area.width - left - right,
                           area.height - top - bottom);
  auto to_px = [&](double t, double y) {
    return cv::Point2d(plot_area.x + t / t_max * plot_area.width,
                       plot_area.y + plot_area.height - y / y_max * plot_area.height);
  };
  // Grid, ticks and labels.
  const double t_step = nice_step(t_max, 10);
  for (double t = 0.0; t <= t_max + 1e-9; t += t_step) {
    const cv::Point2d p = to_px(t, 0.0);
    const int x = static_cast<int>(std::lround(p.x));
    cv::line(img, {x, plot_area.y}, {x, plot_area.y + plot_area.height}, grid, 1);
    const std::string s = fmt::format("{:g}", t);
    cv::putText(img, s, {x - 4 * static_cast<int>(s.size()), plot_area.y + plot_area.height + 18},
                font, 0.42, black, 1, cv::LINE_AA);
  }
  const double y_step = nice_step(y_max, 5);
  for (double y = 0.0; y <= y_max + 1e-9; y += y_step) {
    const int yy = static_cast<int>(std::lround(to_px(0.0, y).y));
    cv::line(img, {plot_area.x, yy}, {plot_area.x + plot_area.width, yy}, grid, 1);
    const std::string s = fmt::format("{:g}", y);
    cv::putText(img, s, {plot_area.x - 10 - 8 * static_cast<int>(s.size()), yy + 5}, font, 0.42,
                black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, plot_area, black, 1);
  cv::putText(img, panel.title, {plot_area.x, area.y + 20}, font, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, "t [s]", {plot_area.x + plot_area.width / 2 - 15, area.y + area.height - 8}, font,
              0.45, black, 1, cv::LINE_AA);
  const std::string y_label = authors_metric ? "optFl, authors [px]" : "optFl (eq 17) [px]";
  cv::Mat label(22, plot_area.height, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, y_label, {std::max(0, plot_area.height / 2 - 70), 16}, font, 0.45, black, 1,
              cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  rotated.copyTo(img(cv::Rect(area.x + 2, plot_area.y, rotated.cols, rotated.rows)));

  // Curves: compensated first, baseline on top (as the paper's dashed line).
  std::vector<const Series*> order;
  for (const auto& s : panel.series) {
    if (!s.dashed) order.push_back(&s);
  }
  for (const auto& s : panel.series) {
    if (s.dashed) order.push_back(&s);
  }
  for (const Series* s : order) {
    const auto& ys = authors_metric ? s->c->optfl_authors : s->c->optfl;
    std::vector<cv::Point2d> pts;
    pts.reserve(ys.size());
    for (std::size_t i = 0; i < ys.size(); ++i) pts.push_back(to_px(s->c->t_s[i], ys[i]));
    draw_polyline(img, pts, s->colour, s->dashed, plot_area);
  }

  // Legend, upper right.
  int max_len = 0;
  for (const auto& s : panel.series) max_len = std::max(max_len, static_cast<int>(s.label.size()));
  const int lw = 50 + 8 * max_len;
  const int lh = 8 + 18 * static_cast<int>(panel.series.size());
  const cv::Rect box(plot_area.x + plot_area.width - lw - 8, plot_area.y + 8, lw, lh);
  cv::rectangle(img, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, box, black, 1);
  for (std::size_t i = 0; i < panel.series.size(); ++i) {
    const auto& s = panel.series[i];
    const int y = box.y + 16 + 18 * static_cast<int>(i);
    const std::vector<cv::Point2d> seg{{box.x + 8.0, y - 4.0}, {box.x + 38.0, y - 4.0}};
    draw_polyline(img, seg, s.colour, s.dashed, box);
    cv::putText(img, s.label, {box.x + 44, y}, font, 0.42, black, 1, cv::LINE_AA);
  }
}

}  // namespace

bool write_csv(const ExperimentResult& result, const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) return false;
  out << "t_s";
  for (const auto& c : result.conditions) out << ',' << condition_name(c.condition);
  for (const auto& c : result.conditions) out << ',' << condition_name(c.condition) << "_authors";
  const bool floors = !result.conditions.front().optfl_floor.empty();
  if (floors) {
    for (const auto& c : result.conditions) out << ',' << condition_name(c.condition) << "_floor";
  }
  out << '\n';
  std::size_t n = 0;
  for (const auto& c : result.conditions) n = std::max(n, c.t_s.size());
  const auto& t = result.conditions.front().t_s;
  for (std::size_t i = 0; i < n; ++i) {
    out << fmt::format("{:.3f}", i < t.size() ? t[i] : 0.0);
    for (const auto& c : result.conditions) out << ',' << (i < c.optfl.size() ? fmt::format("{:.5f}", c.optfl[i]) : "");
    for (const auto& c : result.conditions) {
      out << ',' << (i < c.optfl_authors.size() ? fmt::format("{:.5f}", c.optfl_authors[i]) : "");
    }
    for (const auto& c : result.conditions) {
      if (floors) out << ',' << (i < c.optfl_floor.size() ? fmt::format("{:.5f}", c.optfl_floor[i]) : "");
    }
    out << '\n';
  }
  return static_cast<bool>(out);
}

std::string to_json(const ExperimentResult& result, const RunOptions& options) {
  std::string s;
  s += fmt::format("{{\n  \"experiment\": \"{}\",\n  \"seed\": {},\n  \"ideal\": {},\n",
                   to_string(result.spec.id), options.seed, options.ideal ? "true" : "false");
  s += fmt::format("  \"plant_spread\": {},\n  \"plant\": {},\n", json_number(options.plant_spread, 3),
                   plant_json(plant_params(options)));
  s += fmt::format("  \"window_s\": [{}, {}],\n  \"frames_per_condition\": {},\n",
                   json_number(result.spec.window_start_s - result.spec.script.start_delay_s, 2),
                   json_number(result.spec.window_end_s - result.spec.script.start_delay_s, 2),
                   result.conditions.front().optfl.size());
  s += "  \"conditions\": [\n";
  for (std::size_t i = 0; i < result.conditions.size(); ++i) {
    const auto& c = result.conditions[i];
    s += fmt::format(
        "    {{\"source\": \"{}\", \"control\": \"{}\", \"optfl_mean\": {}, \"optfl_authors_mean\": {}, "
        "\"reduction_pct\": {}, \"reduction_authors_pct\": {}, \"safe_cycles\": {}, \"wall_flow_px\": {}, "
        "\"wall_floor_px\": {}, \"wall_floor_multiple\": {}, \"wall_achievable_pct\": {}, "
        "\"optfl_floor_mean\": {}, \"floor_multiple\": {}, \"achievable_share_pct\": {}}}{}\n",
        est::to_string(c.condition.source), c.condition.baseline() ? "none" : control_name(c.condition.law),
        json_number(c.optfl_mean), json_number(c.optfl_authors_mean), json_number(c.reduction_pct, 2),
        json_number(c.reduction_authors_pct, 2), c.safe_cycles, json_number(c.wall_flow_px),
        json_number(c.wall_floor_px), json_number(c.wall_floor_multiple, 3), json_number(c.wall_achievable_pct, 2),
        json_number(c.optfl_floor_mean), json_number(c.floor_multiple, 3), json_number(c.achievable_share_pct, 2),
        i + 1 < result.conditions.size() ? "," : "");
  }
  s += "  ],\n";
  const Comparisons p = compare(result, false);
  const Comparisons a = compare(result, true);
  s += fmt::format(
      "  \"comparisons_pct_points\": {{\"mean_reduction\": {}, \"kff_over_ifb\": {}, "
      "\"neck_eyes_over_eyes\": {}, \"authors_mean_reduction\": {}, \"authors_kff_over_ifb\": {}, "
      "\"authors_neck_eyes_over_eyes\": {}}},\n",
      json_number(p.mean_reduction_pct, 2), json_number(p.kff_over_ifb_pct, 2),
      json_number(p.neck_eyes_over_eyes_pct, 2), json_number(a.mean_reduction_pct, 2),
      json_number(a.kff_over_ifb_pct, 2), json_number(a.neck_eyes_over_eyes_pct, 2));
  s += fmt::format("  \"wall_time_s\": {}\n}}\n", json_number(result.wall_time_s, 1));
  return s;
}

cv::Mat plot(const ExperimentResult& result, bool authors_metric) {
  const ConditionResult& base = result.conditions.front();
  std::vector<const ConditionResult*> others;
  for (const auto& c : result.conditions) {
    if (!c.condition.baseline()) others.push_back(&c);
  }
  bool one_source = !others.empty();
  for (const auto* c : others) one_source = one_source && c->condition.source == others.front()->condition.source;

  const std::string exp = fmt::format("Exp {}: ", to_string(result.spec.id));
  std::vector<Panel> panels;
  const Series base_series{&base, source_colour(est::Source::none), true, "baseline"};
  if (one_source) {
    // Exp B (fig 9): one panel, one colour per control.
    Panel p{exp + source_label(others.front()->condition.source), {base_series}};
    const cv::Scalar colours[] = {{40, 160, 40}, {30, 30, 220}, {180, 40, 180}};
    std::size_t k = 0;
    for (const auto* c : others) {
      p.series.push_back({c, colours[k++ % 3], false, control_label(c->condition.law)});
    }
    panels.push_back(p);
  } else {
    for (const stab::Law law : {stab::Law::eyes_only, stab::Law::decoupled, stab::Law::full}) {
      Panel p{exp + control_label(law), {base_series}};
      for (const auto* c : others) {
        if (c->condition.law == law) {
          p.series.push_back({c, source_colour(c->condition.source), false, source_label(c->condition.source)});
        }
      }
      if (p.series.size() > 1) panels.push_back(p);
    }
  }

  double t_max = 1.0;
  double base_max = 0.0;
  double all_max = 0.0;
  for (const auto& c : result.conditions) {
    if (!c.t_s.empty()) t_max = std::max(t_max, c.t_s.back());
    for (const double y : authors_metric ? c.optfl_authors : c.optfl) {
      all_max = std::max(all_max, y);
      if (c.condition.baseline()) base_max = std::max(base_max, y);
    }
  }
  double y_max = std::min(std::max(base_max, all_max), 2.0 * std::max(base_max, 1e-3)) * 1.08;
  if (!(y_max > 0.0)) y_max = 1.0;
  t_max = std::ceil(t_max);

  const int width = 1100;
  const int panel_h = 330;
  cv::Mat img(panel_h * static_cast<int>(panels.size()), width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < panels.size(); ++i) {
    draw_panel(img, cv::Rect(0, panel_h * static_cast<int>(i), width, panel_h), panels[i], t_max, y_max,
               authors_metric);
  }
  return img;
}

const ConditionResult* best_condition(const ExperimentResult& result) {
  const ConditionResult* best = nullptr;
  for (const auto& c : result.conditions) {
    if (c.condition.baseline()) continue;
    if (best == nullptr || c.optfl_mean < best->optfl_mean) best = &c;
  }
  return best;
}

bool save_samples(const ExperimentResult& result, const std::filesystem::path& dir) {
  bool ok = true;
  auto save = [&](const ConditionResult& c) {
    if (c.sample_prev.empty() || c.sample_next.empty()) return;
    const std::string name = condition_name(c.condition);
    cv::Mat pair;
    cv::Mat gap(c.sample_prev.rows, 8, c.sample_prev.type(), cv::Scalar(255));
    cv::hconcat(std::vector<cv::Mat>{c.sample_prev, gap, c.sample_next}, pair);
    ok = cv::imwrite((dir / ("sample_" + name + "_pair.png")).string(), pair) && ok;
    cv::Mat flow;
    camera::flow_paper(c.sample_prev, c.sample_next, flow);
    cv::Mat drawn;
    camera::draw_flow(c.sample_next, flow, drawn);
    const std::string caption = fmt::format("{} t={:.2f}s optFl={:.3f}px", name, c.sample_t_s,
                                            camera::optfl_paper_from_flow(flow));
    cv::putText(drawn, caption, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(drawn, caption, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    ok = cv::imwrite((dir / ("sample_" + name + "_flow.png")).string(), drawn) && ok;
  };
  save(result.conditions.front());
  if (const ConditionResult* best = best_condition(result)) save(*best);
  return ok;
}

}  // namespace gazestab::experiments
