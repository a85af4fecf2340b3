#include "identification/lag.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gazestab::ident {
namespace {

constexpr double kScanStepS = 0.1e-3;

struct LagFit {
  double rss = std::numeric_limits<double>::infinity();
  double scale = 0.0;
  double correlation = 0.0;
  std::size_t samples = 0;
  std::vector<double> residual;
};

/// The leading record at t (linear interpolation); false outside it.
bool interpolate(const std::vector<TimedValue>& r, double t, double& v) {
  if (r.size() < 2 || t < r.front().t_s || t > r.back().t_s) return false;
  const auto it = std::upper_bound(r.begin(), r.end(), t,
                                   [](double x, const TimedValue& s) { return x < s.t_s; });
  const auto& b = it == r.end() ? r.back() : *it;
  const auto& a = *(it == r.end() ? it - 2 : it - 1);
  v = b.t_s > a.t_s ? a.value + (b.value - a.value) * (t - a.t_s) / (b.t_s - a.t_s) : a.value;
  return true;
}

LagFit fit_at(const std::vector<TimedValue>& lagging, const std::vector<TimedValue>& leading,
              double tau, bool keep_residual) {
  LagFit f;
  double gl = 0.0, ll = 0.0, gg = 0.0;
  std::vector<std::pair<double, double>> pairs;
  pairs.reserve(lagging.size());
  for (const auto& g : lagging) {
    double v = 0.0;
    if (!interpolate(leading, g.t_s - tau, v)) continue;
    pairs.emplace_back(g.value, v);
    gl += g.value * v;
    ll += v * v;
    gg += g.value * g.value;
  }
  f.samples = pairs.size();
  if (f.samples < 10 || ll <= 0.0 || gg <= 0.0) return f;
  f.scale = gl / ll;
  f.correlation = gl / std::sqrt(ll * gg);
  f.rss = gg - gl * gl / ll;
  if (keep_residual) {
    for (const auto& [g, v] : pairs) f.residual.push_back(g - f.scale * v);
  }
  return f;
}

}  // namespace

std::vector<TimedValue> differentiate(const std::vector<TimedValue>& position) {
  std::vector<TimedValue> rate;
  for (std::size_t i = 1; i < position.size(); ++i) {
    const double dt = position[i].t_s - position[i - 1].t_s;
    if (dt <= 0.0) continue;
    rate.push_back({0.5 * (position[i].t_s + position[i - 1].t_s),
                    (position[i].value - position[i - 1].value) / dt});
  }
  return rate;
}

LagEstimate estimate_lag(const std::vector<TimedValue>& lagging, const std::vector<TimedValue>& leading,
                         double min_lag_s, double max_lag_s) {
  std::vector<double> taus, rss;
  for (double tau = min_lag_s; tau <= max_lag_s + 1e-12; tau += kScanStepS) {
    taus.push_back(tau);
    rss.push_back(fit_at(lagging, leading, tau, false).rss);
  }
  const auto best = static_cast<std::size_t>(std::min_element(rss.begin(), rss.end()) - rss.begin());
  if (taus.empty() || !std::isfinite(rss[best])) {
    throw std::invalid_argument("no overlap between the records to cross-correlate");
  }
  double lag = taus[best];
  if (best > 0 && best + 1 < taus.size()) {
    const double a = rss[best - 1], b = rss[best], c = rss[best + 1];
    const double den = a - 2.0 * b + c;
    if (den > 0.0) lag += 0.5 * kScanStepS * (a - c) / den;
  }
  const LagFit at = fit_at(lagging, leading, lag, true);
  LagEstimate e;
  e.lag_s = lag;
  e.scale = at.scale;
  e.correlation = at.correlation;
  e.samples = at.samples;
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < at.residual.size(); ++i) {
    den += at.residual[i] * at.residual[i];
    if (i > 0) num += at.residual[i] * at.residual[i - 1];
  }
  const double rho = std::clamp(den > 0.0 ? num / den : 0.0, 0.0, 0.98);
  const double sigma2 = at.rss / static_cast<double>(at.samples - 2) * (1.0 + rho) / (1.0 - rho);
  const double limit = std::min(rss[best], at.rss) + 3.84 * sigma2;
  std::size_t lo = best, hi = best;
  while (lo > 0 && rss[lo - 1] <= limit) --lo;
  while (hi + 1 < rss.size() && rss[hi + 1] <= limit) ++hi;
  e.half_width_95_s = std::max({lag - taus[lo], taus[hi] - lag, kScanStepS});
  return e;
}

}  // namespace gazestab::ident
