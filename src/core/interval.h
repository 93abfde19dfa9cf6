#pragma once
// An interval a value must lie in, and how to say so: the one range type behind the checks of
// input (campaign files, command-line options). A value outside it, or not finite, is refused.
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <string>

namespace gonio {

struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool contains(double x) const {
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  // "[0, 90)", "(0, inf]"
  std::string text() const {
    const auto bound = [](double v) {
      return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : fmt::format("{}", v);
    };
    return fmt::format("{}{}, {}{}", lo_open ? "(" : "[", bound(lo), bound(hi), hi_open ? ")" : "]");
  }
};

}  // namespace gonio
