// results.csv read back for `gonio fit` and `gonio report` (fit/measurement_table.h): CSV quoting,
// the header's columns, numbers, ranges, status counts. Every quantity is read, since each takes its
// own path through the standard errors.
#include "fit/measurement_table.h"
#include "fuzz_input.h"

#include <cmath>
#include <stdexcept>

using namespace gonio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::scratch_file("results.csv", fuzz::as_text(data, size));
  for (const std::string& quantity : fit::fittable_quantities()) {
    fit::MeasurementTable table;
    try {
      table = fit::read_results_csv(file, quantity);
    } catch (const std::runtime_error&) {
      continue;  // the documented way to refuse a file
    }
    // What the reader promises of the rows it accepts.
    GONIO_FUZZ_CHECK(!table.points.empty());
    for (const fit::MeasuredPoint& p : table.points) {
      GONIO_FUZZ_CHECK(p.theta_i_deg >= 0.0 && p.theta_i_deg < 90.0);
      GONIO_FUZZ_CHECK(p.theta_r_deg >= 0.0 && p.theta_r_deg <= 90.0);
      GONIO_FUZZ_CHECK(p.phi_i_deg >= 0.0 && p.phi_i_deg <= 360.0 && p.phi_r_deg >= 0.0 && p.phi_r_deg <= 360.0);
      GONIO_FUZZ_CHECK(std::isfinite(p.value) && p.value >= 0.0);
      GONIO_FUZZ_CHECK(std::isfinite(p.standard_error) && p.standard_error >= 0.0);
      GONIO_FUZZ_CHECK(std::isfinite(p.detection_limit) && p.detection_limit >= 0.0);
    }
    for (double wavelength : fit::wavelengths(table))
      GONIO_FUZZ_CHECK(!fit::at_wavelength(table, wavelength).points.empty());
    (void)fit::constrains_anisotropy(table);
  }
  return 0;
}
