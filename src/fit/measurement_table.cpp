#include "fit/measurement_table.h"

#include "core/conventions.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

namespace gonio::fit {
namespace {

// One CSV record (RFC 4180 quoting: "a,b" is one field, "" inside quotes is a quote).
std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  return fields;
}

const std::vector<std::string>& required_columns() {
  static const std::vector<std::string> columns = {"theta_i", "phi_i", "theta_r", "phi_r", "sample_rotation",
                                                   "wavelength_nm", "brdf", "brdf_stderr", "status"};
  return columns;
}

}  // namespace

const std::vector<std::string>& fittable_quantities() {
  static const std::vector<std::string> quantities = {"brdf", "single_bounce_brdf", "multiple_bounce_brdf",
                                                      "cosine_corrected_brdf"};
  return quantities;
}

MeasuredPoint measured_point(double theta_i_deg, double phi_i_deg, double theta_r_deg, double phi_r_deg,
                             double sample_rotation_deg, double wavelength_nm, double value, double standard_error) {
  MeasuredPoint point;
  point.theta_i_deg = theta_i_deg;
  point.phi_i_deg = phi_i_deg;
  point.theta_r_deg = theta_r_deg;
  point.phi_r_deg = phi_r_deg;
  point.sample_rotation_deg = sample_rotation_deg;
  point.wavelength_nm = wavelength_nm;
  point.wi = direction_from_degrees(theta_i_deg, phi_i_deg - sample_rotation_deg);
  point.wo = direction_from_degrees(theta_r_deg, phi_r_deg - sample_rotation_deg);
  point.value = value;
  point.standard_error = standard_error;
  return point;
}

MeasurementTable read_results_csv(const std::filesystem::path& file, const std::string& quantity) {
  const auto& quantities = fittable_quantities();
  if (std::find(quantities.begin(), quantities.end(), quantity) == quantities.end())
    throw std::invalid_argument(fmt::format("unknown quantity '{}'; valid: {}", quantity, fmt::join(quantities, ", ")));
  std::ifstream in(file);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", file.string()));
  const std::string name = file.string();
  std::string line;
  if (!std::getline(in, line) || line.find_first_not_of(" \t\r") == std::string::npos)
    throw std::runtime_error(fmt::format("{}:1: empty file (expected the results.csv header)", name));

  std::map<std::string, std::size_t> column_of;
  const std::vector<std::string> header = split_csv_line(line);
  for (std::size_t i = 0; i < header.size(); ++i) column_of[header[i]] = i;
  std::vector<std::string> needed = required_columns();
  if (quantity != "brdf") needed.push_back(quantity);
  std::vector<std::string> missing;
  for (const auto& column : needed)
    if (!column_of.count(column)) missing.push_back(column);
  if (!missing.empty())
    throw std::runtime_error(
        fmt::format("{}:1: missing column(s) {} (header: {})", name, fmt::join(missing, ", "), line));

  MeasurementTable table;
  table.source = name;
  table.quantity = quantity;
  std::size_t line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> fields = split_csv_line(line);
    if (fields.size() < header.size())
      throw std::runtime_error(
          fmt::format("{}:{}: {} fields, the header has {}", name, line_number, fields.size(), header.size()));
    const std::string& status = fields[column_of.at("status")];
    if (status != "ok") {
      (status.rfind("skipped", 0) == 0 ? table.skipped_rows : table.failed_rows) += 1;
      table.status_counts[status] += 1;
      continue;
    }
    auto number = [&](const std::string& column) {
      const std::string& text = fields[column_of.at(column)];
      double value = 0;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (text.empty() || error != std::errc() || end != text.data() + text.size())
        throw std::runtime_error(
            fmt::format("{}:{}: column {}: '{}' is not a number (status is ok)", name, line_number, column, text));
      if (!std::isfinite(value))
        throw std::runtime_error(fmt::format("{}:{}: column {}: {} is not finite", name, line_number, column, text));
      return value;
    };
    auto angle = [&](const std::string& column, double lower, double upper, bool upper_open) {
      const double value = number(column);
      if (value < lower || value > upper || (upper_open && value == upper))
        throw std::runtime_error(fmt::format("{}:{}: column {}: {} deg is outside [{}, {}{}", name, line_number, column,
                                             value, lower, upper, upper_open ? ")" : "]"));
      return value;
    };
    const double theta_i = angle("theta_i", 0, 90, true);
    const double phi_i = angle("phi_i", 0, 360, false);
    const double theta_r = angle("theta_r", 0, 90, false);
    const double phi_r = angle("phi_r", 0, 360, false);
    const double rotation = angle("sample_rotation", 0, 360, false);
    const double wavelength = number("wavelength_nm");
    const double brdf = number("brdf");
    auto non_negative = [&](const std::string& column) {
      const double value = number(column);
      if (value < 0)
        throw std::runtime_error(fmt::format("{}:{}: column {}: negative value {}", name, line_number, column, value));
      return value;
    };
    const double value = non_negative(quantity);
    const double brdf_stderr = non_negative("brdf_stderr");
    const double cos_theta_r = std::cos(radians_from_degrees(theta_r));
    const bool cosine_corrected = quantity == "cosine_corrected_brdf";
    double sigma = brdf_stderr;
    const auto own_stderr = column_of.find(quantity + "_stderr");  // empty in runs journaled before it existed
    if (quantity != "brdf" && own_stderr != column_of.end() && !fields[own_stderr->second].empty()) {
      sigma = non_negative(quantity + "_stderr");
    } else if (cosine_corrected) {
      sigma = brdf_stderr * cos_theta_r;
    } else if (quantity != "brdf") {
      sigma = brdf > 0 ? brdf_stderr * std::sqrt(std::min(1.0, value / brdf)) : brdf_stderr;
    }
    MeasuredPoint point = measured_point(theta_i, phi_i, theta_r, phi_r, rotation, wavelength, value, sigma);
    point.line = line_number;
    if (column_of.count("rays") && column_of.count("solid_angle_sr")) {
      const double rays = number("rays"), solid_angle_sr = number("solid_angle_sr");
      if (!(rays >= 1) || !(solid_angle_sr > 0))
        throw std::runtime_error(fmt::format("{}:{}: columns rays, solid_angle_sr: {} rays into {} sr cannot be a "
                                             "measurement",
                                             name, line_number, rays, solid_angle_sr));
      point.detection_limit = detection_limit(rays, solid_angle_sr, cosine_corrected ? 1.0 : cos_theta_r);
    }
    table.points.push_back(point);
  }
  if (line_number == 1) throw std::runtime_error(fmt::format("{}:1: no data rows after the header", name));
  if (table.points.empty())
    throw std::runtime_error(fmt::format("{}: no row with status ok ({} skipped, {} failed)", name, table.skipped_rows,
                                         table.failed_rows));
  return table;
}

double detection_limit(double rays, double solid_angle_sr, double cos_theta_r) {
  return cos_theta_r > 0 ? 1.0 / (rays * solid_angle_sr * cos_theta_r) : 0.0;
}

std::vector<double> wavelengths(const MeasurementTable& table) {
  std::set<double> distinct;
  for (const auto& point : table.points) distinct.insert(point.wavelength_nm);
  return {distinct.begin(), distinct.end()};
}

MeasurementTable at_wavelength(const MeasurementTable& table, double wavelength_nm) {
  MeasurementTable subset = table;
  subset.points.clear();
  for (const auto& point : table.points)
    if (point.wavelength_nm == wavelength_nm) subset.points.push_back(point);
  return subset;
}

bool constrains_anisotropy(const MeasurementTable& table) {
  std::set<long> plane_azimuths;  // φi − ψ mod 180°, in 1e-6° steps
  for (const auto& point : table.points) {
    if (point.theta_r_deg == 0.0 || point.theta_i_deg == 0.0) continue;  // at the pole φ means nothing
    const double sine = std::sin(radians_from_degrees(point.phi_r_deg - point.phi_i_deg));
    if (std::abs(sine) > 1e-6) return true;
    const double azimuth = std::fmod(std::fmod(point.phi_i_deg - point.sample_rotation_deg, 180.0) + 180.0, 180.0);
    plane_azimuths.insert(std::lround(azimuth * 1e6) % 180000000L);
  }
  return plane_azimuths.size() > 1;
}

}  // namespace gonio::fit
