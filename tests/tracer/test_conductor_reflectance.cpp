// The tracer's batch Fresnel (tracer/conductor_reflectance.h) against the reference
// optics::fresnel_conductor, on the extreme grid of the stability report, and its values
// independent of the batch they are computed in (vector lanes and scalar remainder alike).
#include "tracer/conductor_reflectance.h"

#include "core/conventions.h"
#include "optics/fresnel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <vector>

using namespace gonio;
using gonio::tracer::ConductorReflectance;

namespace {

std::vector<double> grid_cosines() {
  std::vector<double> cosines;
  for (double theta_deg : {0.0, 1e-6, 10.0, 30.0, 41.8, 45.0, 60.0, 80.0, 89.0, 89.9, 89.9999, 90.0})
    cosines.push_back(std::cos(theta_deg * kPi / 180.0));
  for (int i = 0; i <= 97; ++i) cosines.push_back(i / 97.0);  // an odd count: lanes and remainder
  return cosines;
}

const std::vector<double> kIndexReal{1.0 + 1e-9, 1.0001, 1.005,     1.01, 1.5,  2.0,
                                     10.0,       100.0,  1.0 / 1.5, 0.5,  0.05, 0.02};
const std::vector<double> kIndexImaginary{0.0, 1e-12, 1e-3, 1e-2, 0.1, 1.0, 5.0, 20.0, 100.0, 1000.0};

TEST(ConductorReflectance, AgreesWithTheReferenceFresnelOnTheExtremeGrid) {
  const std::vector<double> cosines = grid_cosines();
  std::vector<double> reflectance(cosines.size());
  double worst = 0.0;
  for (double n : kIndexReal)
    for (double k : kIndexImaginary) {
      const std::complex<double> eta(n, k);
      ConductorReflectance(eta).batch(cosines.data(), cosines.size(), reflectance.data());
      for (std::size_t i = 0; i < cosines.size(); ++i) {
        const double reference = optics::fresnel_conductor(cosines[i], eta).R;
        ASSERT_TRUE(std::isfinite(reflectance[i])) << "n " << n << " k " << k << " cos " << cosines[i];
        ASSERT_GE(reflectance[i], 0.0);
        ASSERT_LE(reflectance[i], 1.0);
        const double error = std::abs(reflectance[i] - reference);
        EXPECT_LT(error, 4e-15) << "n " << n << " k " << k << " cos " << cosines[i];
        worst = std::max(worst, error);
      }
    }
  char worst_text[32];
  std::snprintf(worst_text, sizeof worst_text, "%.3g", worst);
  RecordProperty("max_absolute_error", worst_text);
}

TEST(ConductorReflectance, EachValueIsTheSameWhateverItsBatch) {
  const std::vector<double> cosines = grid_cosines();
  std::vector<double> together(cosines.size());
  for (double n : kIndexReal)
    for (double k : kIndexImaginary) {
      const ConductorReflectance fresnel(std::complex<double>(n, k));
      fresnel.batch(cosines.data(), cosines.size(), together.data());
      for (std::size_t i = 0; i < cosines.size(); ++i) {
        double alone = 0.0;
        fresnel.batch(&cosines[i], 1, &alone);
        ASSERT_EQ(std::memcmp(&alone, &together[i], sizeof alone), 0)
            << "n " << n << " k " << k << " cos " << cosines[i] << ": " << alone << " vs " << together[i];
      }
    }
}

}  // namespace
