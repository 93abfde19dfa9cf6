#pragma once
// Microfacet normal distributions: the one interface the BRDF models, the albedo integrator and
// the tracer's microsurface generators use. Concrete distributions: Beckmann, GGX
// (Trowbridge-Reitz), and the seed lecture's Gaussian. The formulas themselves live, once, as
// templates in optics/microfacet_formulas.h (evaluated in double here, in quad by the stability
// report).
//
// Vectors are unit vectors in the local frame of core/conventions.h (z = mean surface normal).
#include "optics/microfacet_formulas.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

namespace gonio::optics {

class MicrofacetDistribution {
 public:
  virtual ~MicrofacetDistribution() = default;
  virtual std::string name() const = 0;  // "beckmann", "ggx", "gaussian"
  virtual double alpha_x() const = 0;
  virtual double alpha_y() const = 0;
  bool is_isotropic() const { return alpha_x() == alpha_y(); }

  // Normalized: ∫ D(m) cos θm dωm = 1; 0 for m.z ≤ 0.
  virtual double D(const glm::dvec3& m) const = 0;
  // Smith Λ(ω), ≥ 0; +∞ for ω on the horizon (so G1 = 0 there).
  virtual double Lambda(const glm::dvec3& w) const = 0;
  // cos θω (1 + Λ(ω)) = ∫ ⟨ω·m⟩ D(m) dm, the projected area of the microfacets visible from ω
  // (Heitz 2014); finite and positive also at θω = 90°. For ω.z ≥ 0.
  virtual double projected_area(const glm::dvec3& w) const = 0;

  // Smith masking G1(ω) = 1 / (1 + Λ(ω)); 0 for ω.z ≤ 0 (below the mean surface nothing is seen).
  double G1(const glm::dvec3& w) const;
  // G1(ω, m) = χ⁺(ω·m) / (1 + Λ(ω)).
  double G1(const glm::dvec3& w, const glm::dvec3& m) const;

  // A normal with density D(m) cos θm (per steradian), u ∈ [0,1)².
  virtual glm::dvec3 sample_normal(const glm::dvec2& u) const = 0;
  double pdf_normal(const glm::dvec3& m) const;  // D(m) cos θm

  virtual bool has_visible_normal_sampling() const = 0;
  // A normal with the density of visible normals D_ω(m) = G1(ω) max(0, ω·m) D(m) / cos θω
  // (Heitz & d'Eon 2014; Heitz 2018), for ω.z ≥ 0 (including the horizon). Throws
  // std::logic_error where no such sampler exists, std::invalid_argument for ω.z < 0.
  virtual glm::dvec3 sample_visible_normal(const glm::dvec3& w, const glm::dvec2& u) const = 0;
  // max(0, ω·m) D(m) / (cos θω (1 + Λ(ω))): the same density, well defined at θω = 90°.
  double pdf_visible_normal(const glm::dvec3& w, const glm::dvec3& m) const;
};

// Beckmann, anisotropic; exact erf Smith Λ; D cos θ sampling by slopes; visible normals by
// Heitz & d'Eon 2014 (stretch, sample the α = 1 visible slopes, unstretch).
class BeckmannDistribution final : public MicrofacetDistribution {
 public:
  BeckmannDistribution(double alpha_x, double alpha_y);
  std::string name() const override { return "beckmann"; }
  double alpha_x() const override { return alpha_x_; }
  double alpha_y() const override { return alpha_y_; }
  double D(const glm::dvec3& m) const override { return beckmann_D(m.x, m.y, m.z, alpha_x_, alpha_y_); }
  double Lambda(const glm::dvec3& w) const override { return beckmann_lambda(w.x, w.y, w.z, alpha_x_, alpha_y_); }
  double projected_area(const glm::dvec3& w) const override;
  glm::dvec3 sample_normal(const glm::dvec2& u) const override;
  bool has_visible_normal_sampling() const override { return true; }
  glm::dvec3 sample_visible_normal(const glm::dvec3& w, const glm::dvec2& u) const override;

 private:
  double alpha_x_, alpha_y_;
};

// GGX / Trowbridge-Reitz, anisotropic; visible normals by Heitz 2018 (JCGT 7(4)).
class GgxDistribution final : public MicrofacetDistribution {
 public:
  GgxDistribution(double alpha_x, double alpha_y);
  std::string name() const override { return "ggx"; }
  double alpha_x() const override { return alpha_x_; }
  double alpha_y() const override { return alpha_y_; }
  double D(const glm::dvec3& m) const override { return ggx_D(m.x, m.y, m.z, alpha_x_, alpha_y_); }
  double Lambda(const glm::dvec3& w) const override { return ggx_lambda(w.x, w.y, w.z, alpha_x_, alpha_y_); }
  double projected_area(const glm::dvec3& w) const override;
  glm::dvec3 sample_normal(const glm::dvec2& u) const override;
  bool has_visible_normal_sampling() const override { return true; }
  glm::dvec3 sample_visible_normal(const glm::dvec3& w, const glm::dvec2& u) const override;

 private:
  double alpha_x_, alpha_y_;
};

// The seed lecture's D = c exp(−(θ/m)²), m = alpha (isotropic only), c exact by quadrature.
// Λ has no closed form: each call integrates it (gaussian_lambda_cos: ~1e-13 relative, a few
// hundred exp/sin evaluations, i.e. 10-40 µs — fine for tests and quadrature, not for inner
// loops of a tracer, which only samples D; a tabulated Λ would be the next step if needed). D cos θ is sampled by a
// tabulated CDF over θ (1024 cells), refined per sample by Newton iteration on the exact CDF (~1-2 µs per sample). No
// visible-normal sampler is known for it: has_visible_normal_sampling() is false and sample_visible_normal throws.
class GaussianDistribution final : public MicrofacetDistribution {
 public:
  explicit GaussianDistribution(double width);
  std::string name() const override { return "gaussian"; }
  double alpha_x() const override { return width_; }
  double alpha_y() const override { return width_; }
  double normalization() const { return normalization_; }  // c
  double D(const glm::dvec3& m) const override { return gaussian_D(m.x, m.y, m.z, width_, normalization_); }
  double Lambda(const glm::dvec3& w) const override;
  double projected_area(const glm::dvec3& w) const override;
  glm::dvec3 sample_normal(const glm::dvec2& u) const override;
  bool has_visible_normal_sampling() const override { return false; }
  glm::dvec3 sample_visible_normal(const glm::dvec3& w, const glm::dvec2& u) const override;

 private:
  double pdf_theta(double theta) const;  // density of θm: 2π c exp(−θ²/m²) cos θ sin θ
  double width_, normalization_;
  double theta_end_;                // the CDF table covers θ ∈ [0, theta_end_] (π/2 or 10 m)
  std::vector<double> cdf_;         // CDF of θm at theta_end_ · k / (cdf_.size() − 1)
};

// name: "beckmann" | "ggx" | "gaussian"; alpha_y defaults (−1) to alpha_x. Throws
// std::invalid_argument for unknown names, alpha ≤ 0 or non-finite, or anisotropy where it is not
// defined (gaussian).
std::unique_ptr<MicrofacetDistribution> make_distribution(const std::string& name, double alpha_x, double alpha_y = -1);
std::vector<std::string> distribution_names();

}  // namespace gonio::optics
