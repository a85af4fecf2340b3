// A function of the loop's period, evaluated again only when the period changes: the period is
// constant in a run, and a transcendental function of it (a filter's step factor, a forgetting
// factor) need not run every cycle. The function may depend on constants besides dt, never on
// anything that changes at run time.
#pragma once

#include <limits>

namespace gazestab {

class PerPeriod {
 public:
  template <typename F>
  double operator()(double dt, F&& f) noexcept {
    if (!(dt == dt_)) {  // the first call too (NaN equals nothing)
      value_ = f(dt);
      dt_ = dt;
    }
    return value_;
  }

 private:
  double dt_ = std::numeric_limits<double>::quiet_NaN();
  double value_ = 0.0;
};

}  // namespace gazestab
