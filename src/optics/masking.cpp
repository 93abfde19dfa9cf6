#include "optics/masking.h"

#include <stdexcept>

namespace gonio::optics {

MaskingModel masking_model_from_name(const std::string& name) {
  if (name == "vcavity") return MaskingModel::VCavity;
  if (name == "smith-separable") return MaskingModel::SmithSeparable;
  if (name == "smith-correlated") return MaskingModel::SmithCorrelated;
  throw std::invalid_argument("unknown masking model '" + name +
                              "' (choose vcavity, smith-separable or smith-correlated)");
}

std::string masking_model_name(MaskingModel model) {
  switch (model) {
    case MaskingModel::VCavity: return "vcavity";
    case MaskingModel::SmithSeparable: return "smith-separable";
    case MaskingModel::SmithCorrelated: return "smith-correlated";
  }
  throw std::invalid_argument("masking_model_name: not a MaskingModel value");
}

std::vector<std::string> masking_model_names() { return {"vcavity", "smith-separable", "smith-correlated"}; }

double masking_shadowing(MaskingModel model, const MicrofacetDistribution& distribution, const glm::dvec3& wi,
                         const glm::dvec3& wo, const glm::dvec3& m) {
  return masking_shadowing_of(model, wi, wo, m.z, glm::dot(wi, m), glm::dot(wo, m),
                              [&](const glm::dvec3& w) { return distribution.Lambda(w); });
}

}  // namespace gonio::optics
