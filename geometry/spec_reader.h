#pragma once
// The key=value list of one sample SPEC ("vgroove:angle=45,axis=30"), read key by key. Every
// error is a std::invalid_argument naming the SPEC and the key: "sample 'SPEC': key 'angle': ...".
#include <map>
#include <set>
#include <string>
#include <vector>

namespace gonio::geometry {

class SpecReader {
 public:
  // `entries` are the SPEC's comma-separated parts after "KIND:"; a key outside `allowed_keys` is
  // refused naming the key, the kind and the keys it takes.
  SpecReader(std::string spec, std::string kind, const std::vector<std::string>& entries,
             std::set<std::string> allowed_keys);

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  const std::string& text(const std::string& key) const;  // the value; missing: an error
  double number(const std::string& key) const;            // finite
  double number(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }
  // A number in the open interval (lo, hi), or the closed one.
  double number_in(const std::string& key, double lo, double hi, bool closed) const;
  // An integer in [lo, hi], `fallback` when the key is absent.
  unsigned long long integer(const std::string& key, unsigned long long fallback, unsigned long long lo,
                             unsigned long long hi) const;
  bool flag(const std::string& key) const;  // 0/1/false/true, false when absent

  [[noreturn]] void fail(const std::string& what) const;
  [[noreturn]] void fail_key(const std::string& key, const std::string& what) const;

 private:
  std::string spec_, kind_;
  std::set<std::string> allowed_;
  std::map<std::string, std::string> values_;
};

}  // namespace gonio::geometry
