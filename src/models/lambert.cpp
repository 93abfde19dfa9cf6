#include "models/lambert.h"

#include "models/model_base.h"

namespace gonio::models {
namespace {

// f = ρ/π (Lambert 1760, Photometria).
class LambertBrdf final : public FormulaBrdf<LambertBrdf> {
 public:
  explicit LambertBrdf(double albedo) : albedo_(albedo) {}
  template <class T> T f(const Vec3<T>& wi, const Vec3<T>& wo) const {
    return above_horizon(wi, wo) ? T(albedo_) / math::pi<T>() : T(0);
  }

 private:
  double albedo_;
};

}  // namespace

std::unique_ptr<BrdfModel> make_lambert() {
  ModelTraits traits{
      .name = "lambert",
      .description = "Lambert (Lambert 1760, Photometria): f = rho/pi. Reciprocal. Energy-bounded: the "
                     "directional albedo is exactly rho at every angle.",
      .parameters = {{"rho", 0.5, 0.0, 1.0, "albedo (diffuse reflectance)"}},
      .reciprocal = true,
      .energy_bounded = true,
  };
  return std::make_unique<DescribedModel>(std::move(traits), [](std::span<const double> p) {
    return std::make_unique<LambertBrdf>(p[0]);
  });
}

}  // namespace gonio::models
