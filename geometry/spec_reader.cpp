#include "geometry/spec_reader.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace gonio::geometry {
namespace {

// 0.5, 90, 1e-3: the shortest decimal text of a bound, for messages.
std::string format(double value) {
  std::string text = std::to_string(value);
  text.erase(text.find_last_not_of('0') + 1);
  if (text.back() == '.') text.pop_back();
  return text;
}

}  // namespace

SpecReader::SpecReader(std::string spec, std::string kind, const std::vector<std::string>& entries,
                       std::set<std::string> allowed_keys)
    : spec_(std::move(spec)), kind_(std::move(kind)), allowed_(std::move(allowed_keys)) {
  for (const std::string& entry : entries) {
    const auto equals = entry.find('=');
    if (equals == std::string::npos || equals == 0) fail("'" + entry + "' is not of the form key=value");
    const std::string key = entry.substr(0, equals);
    if (!allowed_.count(key)) {
      std::string list;
      for (const auto& allowed : allowed_) list += (list.empty() ? "" : ", ") + allowed;
      fail("unknown key '" + key + "' (" + kind_ + " takes " + (list.empty() ? "no keys" : list) + ")");
    }
    if (!values_.emplace(key, entry.substr(equals + 1)).second) fail_key(key, "given twice");
  }
}

const std::string& SpecReader::text(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) fail_key(key, "missing (required for " + kind_ + ")");
  return it->second;
}

double SpecReader::number(const std::string& key) const {
  const std::string& value = text(key);
  double result = 0.0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), result);
  if (error != std::errc() || end != value.data() + value.size() || !std::isfinite(result))
    fail_key(key, "'" + value + "' is not a number");
  return result;
}

double SpecReader::number_in(const std::string& key, double lo, double hi, bool closed) const {
  const double value = number(key);
  const bool inside = closed ? (value >= lo && value <= hi) : (value > lo && value < hi);
  if (!inside)
    fail_key(key,
             text(key) + " is outside " + (closed ? "[" : "(") + format(lo) + ", " + format(hi) + (closed ? "]" : ")"));
  return value;
}

unsigned long long SpecReader::integer(const std::string& key, unsigned long long fallback, unsigned long long lo,
                                       unsigned long long hi) const {
  if (!has(key)) return fallback;
  const std::string& value = text(key);
  unsigned long long result = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), result);
  if (error != std::errc() || end != value.data() + value.size())
    fail_key(key, "'" + value + "' is not a non-negative integer");
  if (result < lo || result > hi)
    fail_key(key, value + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return result;
}

bool SpecReader::flag(const std::string& key) const {
  if (!has(key)) return false;
  const std::string& value = text(key);
  if (value == "1" || value == "true") return true;
  if (value == "0" || value == "false") return false;
  fail_key(key, "'" + value + "' is not 0 or 1");
}

void SpecReader::fail(const std::string& what) const { throw std::invalid_argument("sample '" + spec_ + "': " + what); }

void SpecReader::fail_key(const std::string& key, const std::string& what) const { fail("key '" + key + "': " + what); }

}  // namespace gonio::geometry
