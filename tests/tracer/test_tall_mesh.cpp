// A finite mesh under an oblique beam: the beam fills the mesh's rectangle on the sample plane
// (its bounding box's floor), so however tall the mesh, a heightfield covering its rectangle
// intercepts every ray. Aimed at the box's top instead, the beam of a pyramid three times taller
// than wide landed beside it at θi = 30° and 90% of the rays were reported missed.
#include "common/scratch_files.h"
#include "common/traced_sample.h"
#include "core/conventions.h"

#include <gtest/gtest.h>


namespace gonio::tracer {
namespace {

TEST(TallMesh, AnObliqueBeamFillsTheRectangleOfATallMesh) {
  const gonio::testing::TracedSampleFixture fixture("mesh:" +
                                                    gonio::testing::write_pyramid_obj("tall-mesh", 3.0));
  for (double theta_i_deg : {0.0, 30.0, 60.0, 80.0}) {
    TraceSettings settings;
    settings.incident_direction = direction_from_degrees(theta_i_deg, 20.0);
    settings.rays = 4000;
    settings.seed = 3;
    settings.eta = {{0.2, 3.0}};  // gold-like: the Fresnel weights are applied per chunk of paths
    const TraceResult result = fixture.sample.trace(settings);
    EXPECT_EQ(result.energy.missed[0], 0.0) << "θi = " << theta_i_deg;
    EXPECT_NEAR(result.energy.escaped[0] + result.energy.absorbed[0] + result.energy.truncated[0], 1.0, 1e-12)
        << "θi = " << theta_i_deg;
    EXPECT_GT(result.energy.absorbed[0], 0.0) << "θi = " << theta_i_deg;  // every ray bounced
  }
}

}  // namespace
}  // namespace gonio::tracer
