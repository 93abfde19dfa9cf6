#include "cli/option_ranges.h"

#include <fmt/format.h>

#include <charconv>
#include <cstdlib>

namespace gonio::cli {

CLI::Validator integer_in(std::int64_t lo, std::int64_t hi) {
  const std::string range = fmt::format("[{}, {}]", lo, hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        std::int64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (error == std::errc::result_out_of_range) return fmt::format("{} is outside {}", text, range);
        if (error != std::errc() || stop != end) return fmt::format("'{}' is not a whole number", text);
        if (value < lo || value > hi) return fmt::format("{} is outside {}", text, range);
        return {};
      },
      "in " + range);
}

CLI::Validator number_in(const Interval& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || *end != '\0') return fmt::format("'{}' is not a number", text);
        if (!std::isfinite(value)) return fmt::format("{} is not a finite number", text);
        if (!range.contains(value)) return fmt::format("{} is outside {}", text, range.text());
        return {};
      },
      "in " + range.text());
}

}  // namespace gonio::cli
