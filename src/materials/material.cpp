#include "materials/material.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace gonio::materials {
namespace {

// Why a sample may not follow `previous` in a table ("" when it may). One rule for tables built
// in code and tables read from files.
std::string sample_problem(const IndexSample* previous, const IndexSample& sample) {
  std::ostringstream problem;
  if (!std::isfinite(sample.wavelength_nm) || sample.wavelength_nm <= 0.0)
    problem << "wavelength " << sample.wavelength_nm << " nm is not a positive number";
  else if (previous && !(sample.wavelength_nm > previous->wavelength_nm))
    problem << "wavelength " << sample.wavelength_nm << " nm does not increase (previous row "
            << previous->wavelength_nm << " nm)";
  else if (!std::isfinite(sample.n) || sample.n <= 0.0)
    problem << "n = " << sample.n << " is not a positive number";
  else if (!std::isfinite(sample.k) || sample.k < 0.0)
    problem << "k = " << sample.k << " is not a non-negative number";
  return problem.str();
}

std::string lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return text;
}

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t\r") - first + 1);
}

// The number in `field` (whole field, surrounding blanks allowed); false if it is not one.
bool parse_number(const std::string& field, double& value) {
  const std::string text = trim(field);
  const char* end = text.data() + text.size();
  const auto [ptr, error] = std::from_chars(text.data(), end, value);
  return error == std::errc() && ptr == end && !text.empty();
}

constexpr const char* kHeader = "wavelength_nm,n,k";

}  // namespace

MaterialTable::MaterialTable(std::string name, std::string source, std::vector<IndexSample> samples)
    : name_(std::move(name)), source_(std::move(source)), samples_(std::move(samples)) {
  if (samples_.size() < 2)
    throw std::invalid_argument("material '" + name_ + "': a table needs at least two rows, got " +
                                std::to_string(samples_.size()));
  for (std::size_t row = 0; row < samples_.size(); ++row) {
    const std::string problem = sample_problem(row ? &samples_[row - 1] : nullptr, samples_[row]);
    if (!problem.empty())
      throw std::invalid_argument("material '" + name_ + "', row " + std::to_string(row + 1) + ": " + problem);
  }
}

std::complex<double> MaterialTable::index_at(double wavelength_nm) const {
  if (!(wavelength_nm >= min_wavelength_nm() && wavelength_nm <= max_wavelength_nm())) {
    std::ostringstream message;
    message << "material '" << name_ << "': wavelength " << wavelength_nm << " nm is outside its table ("
            << min_wavelength_nm() << " to " << max_wavelength_nm() << " nm)";
    throw std::out_of_range(message.str());
  }
  // First sample with a larger wavelength; the segment [upper − 1, upper] contains the wavelength.
  auto upper = std::upper_bound(samples_.begin(), samples_.end(), wavelength_nm,
                                [](double w, const IndexSample& s) { return w < s.wavelength_nm; });
  if (upper == samples_.end()) return {samples_.back().n, samples_.back().k};  // the last sample itself
  const IndexSample& a = *(upper - 1);
  const IndexSample& b = *upper;
  const double t = (wavelength_nm - a.wavelength_nm) / (b.wavelength_nm - a.wavelength_nm);  // 0 at a sample
  return {a.n + t * (b.n - a.n), a.k + t * (b.k - a.k)};
}

MaterialTable load_material_file(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot open material file '" + path + "'");
  std::string source, doi;
  std::vector<IndexSample> samples;
  bool header_seen = false;
  std::string line;
  for (int line_number = 1; std::getline(file, line); ++line_number) {
    auto fail = [&](const std::string& what) {
      throw std::runtime_error(path + ":" + std::to_string(line_number) + ": " + what);
    };
    const std::string text = trim(line);
    if (text.empty()) continue;
    if (text[0] == '#') {  // comment; "# source: …" and "# doi: …" are the citation
      const std::string comment = trim(text.substr(1));
      if (comment.rfind("source:", 0) == 0) source = trim(comment.substr(7));
      if (comment.rfind("doi:", 0) == 0) doi = trim(comment.substr(4));
      continue;
    }
    if (!header_seen) {
      if (text != kHeader) fail("expected the header line '" + std::string(kHeader) + "', got '" + text + "'");
      header_seen = true;
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream row(text);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    if (fields.size() != 3) fail("expected 3 comma-separated numbers (wavelength_nm,n,k), got '" + text + "'");
    IndexSample sample{};
    double* values[] = {&sample.wavelength_nm, &sample.n, &sample.k};
    for (int i = 0; i < 3; ++i)
      if (!parse_number(fields[i], *values[i])) {
        std::string what = "'";  // (built by appending: GCC 12's -Wrestrict misfires on "'" + string)
        what += trim(fields[i]);
        fail(what + "' is not a number");
      }
    const std::string problem = sample_problem(samples.empty() ? nullptr : &samples.back(), sample);
    if (!problem.empty()) fail(problem);
    samples.push_back(sample);
  }
  if (!header_seen) throw std::runtime_error(path + ": no header line '" + std::string(kHeader) + "'");
  if (samples.size() < 2) throw std::runtime_error(path + ": a table needs at least two rows");
  if (source.empty()) throw std::runtime_error(path + ": no '# source: …' line naming where the data come from");
  if (!doi.empty()) source += ", " + doi;
  return MaterialTable(std::filesystem::path(path).stem().string(), source, std::move(samples));
}

std::string materials_directory() {
  if (const char* directory = std::getenv("GONIO_MATERIALS_DIR"); directory && *directory) return directory;
  return GONIO_SOURCE_DIR "/configs/materials";
}

std::vector<std::string> available_materials() {
  const std::filesystem::path directory = materials_directory();
  std::error_code error;
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error))
    if (entry.is_regular_file() && entry.path().extension() == ".csv") names.push_back(entry.path().stem().string());
  if (error)
    throw std::runtime_error("cannot read the materials directory '" + directory.string() + "' (" + error.message() +
                             "; set GONIO_MATERIALS_DIR to override)");
  std::sort(names.begin(), names.end());
  return names;
}

const MaterialTable& find_material(const std::string& name) {
  static std::mutex mutex;
  // By directory and lower-case name, so a repeated lookup neither scans the directory nor parses.
  static std::map<std::string, std::unique_ptr<MaterialTable>> cache;
  const std::string directory = materials_directory();
  const std::string key = directory + "\n" + lowercase(name);
  std::lock_guard lock(mutex);
  if (auto cached = cache.find(key); cached != cache.end()) return *cached->second;

  const std::vector<std::string> names = available_materials();
  const auto match = std::find_if(names.begin(), names.end(), [&](const std::string& candidate) {
    return lowercase(candidate) == lowercase(name);
  });
  if (match == names.end()) {
    std::string list;
    for (const std::string& candidate : names) list += (list.empty() ? "" : ", ") + candidate;
    throw std::invalid_argument("unknown material '" + name + "'; available: " + (list.empty() ? "none" : list) +
                                " (in " + directory + ")");
  }
  auto table = std::make_unique<MaterialTable>(
      load_material_file((std::filesystem::path(directory) / (*match + ".csv")).string()));
  return *cache.emplace(key, std::move(table)).first->second;
}

}  // namespace gonio::materials
