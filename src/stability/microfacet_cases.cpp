// Stability cases for the microfacet distributions and masking-shadowing
// (optics/microfacet_formulas.h, optics/masking.h), in double against quad.
#include "core/conventions.h"
#include "optics/masking.h"
#include "optics/microfacet.h"
#include "stability/stability_report.h"

#include <fmt/format.h>

#include <array>

namespace gonio::stability {
namespace {

using Metric = FormulaCheck::Metric;

template <class T> struct Vec3 { T x, y, z; };

template <class T> Vec3<T> to(const glm::dvec3& v) { return {T(v.x), T(v.y), T(v.z)}; }

// h = (ωi + ωo)/|ωi + ωo| computed in T from the same double inputs: quad gives the exact half
// vector of the double directions, double gives what production code gets.
template <class T> Vec3<T> half_vector(const glm::dvec3& wi, const glm::dvec3& wo) {
  const T x = T(wi.x) + T(wo.x), y = T(wi.y) + T(wo.y), z = T(wi.z) + T(wo.z);
  const T length = math::sqrt(x * x + y * y + z * z);
  return {x / length, y / length, z / length};
}

template <class T> T dot(const Vec3<T>& a, const glm::dvec3& b) { return a.x * T(b.x) + a.y * T(b.y) + a.z * T(b.z); }

struct Distribution {
  std::string name;
  double alpha_x, alpha_y;
};

// D, Λ of one distribution in T.
template <class T> T D_of(const Distribution& d, const Vec3<T>& m) {
  if (d.name == "beckmann") return optics::beckmann_D<T>(m.x, m.y, m.z, T(d.alpha_x), T(d.alpha_y));
  if (d.name == "ggx") return optics::ggx_D<T>(m.x, m.y, m.z, T(d.alpha_x), T(d.alpha_y));
  return optics::gaussian_D<T>(m.x, m.y, m.z, T(d.alpha_x), optics::gaussian_normalization<T>(T(d.alpha_x)));
}

template <class T> T lambda_of(const Distribution& d, const Vec3<T>& w) {
  if (d.name == "beckmann") return optics::beckmann_lambda<T>(w.x, w.y, w.z, T(d.alpha_x), T(d.alpha_y));
  if (d.name == "ggx") return optics::ggx_lambda<T>(w.x, w.y, w.z, T(d.alpha_x), T(d.alpha_y));
  return optics::gaussian_lambda<T>(w.x, w.y, w.z, T(d.alpha_x), optics::gaussian_normalization<T>(T(d.alpha_x)));
}

// The five cosines of the V-cavity G for (ωi, ωo, m) in T.
template <class T> T vcavity_of(const glm::dvec3& wi, const glm::dvec3& wo, const Vec3<T>& m) {
  return optics::vcavity_G<T>(m.z, T(wi.z), T(wo.z), dot(m, wi), dot(m, wo));
}

}  // namespace

void add_microfacet_checks(StabilityReport& report) {
  // D(m) and Λ(ω) from exact double inputs: rounding of the formula only.
  FormulaCheck d_check("microfacet.D(m)", Metric::Relative, 1e-12);
  FormulaCheck lambda_check("microfacet.Lambda", Metric::Relative, 1e-12);
  FormulaCheck g1_check("microfacet.G1", Metric::Relative, 1e-12, 0, 1);
  // D at the half vector of (ωi, ωo) near the highlight, α down to 1e-4: the half vector's own
  // rounding (1e-16 in slope) is amplified by (tan θh/α²); 1e-9 is what that input allows.
  FormulaCheck d_half_check("microfacet.D(half vector)", Metric::Relative, 1e-9);
  FormulaCheck vcavity_check("masking.vcavity_G", Metric::Relative, 1e-12, 0, 1);
  FormulaCheck separable_check("masking.smith_separable_G", Metric::Relative, 1e-11, 0, 1);
  FormulaCheck correlated_check("masking.smith_correlated_G", Metric::Relative, 1e-11, 0, 1);

  std::vector<Distribution> distributions;
  for (double alpha : extreme_alphas()) {
    distributions.push_back({"beckmann", alpha, alpha});
    distributions.push_back({"ggx", alpha, alpha});
    distributions.push_back({"gaussian", alpha, alpha});
    distributions.push_back({"beckmann", alpha, std::min(5.0, 3.0 * alpha)});
    distributions.push_back({"ggx", alpha, std::min(5.0, 3.0 * alpha)});
  }
  const std::vector<double> angles = extreme_angles_deg();
  for (const auto& dist : distributions) {
    const bool gaussian = dist.name == "gaussian";  // isotropic; its quad Λ is costly: one φ
    const std::vector<double> phis = gaussian ? std::vector<double>{30.0} : std::vector<double>{0.0, 30.0, 90.0};
    auto describe_dist = [&] { return fmt::format("{} ax={:g} ay={:g}", dist.name, dist.alpha_x, dist.alpha_y); };
    // D over normals at every angle, and at slopes of a few α (where D is non-negligible).
    std::vector<double> normal_angles = angles;
    for (double k : {0.1, 1.0, 3.0, 10.0}) normal_angles.push_back(degrees_from_radians(std::atan(k * dist.alpha_x)));
    for (double theta : normal_angles) {
      for (double phi : phis) {
        const glm::dvec3 m = direction_from_degrees(theta, phi);
        auto describe = [&] { return describe_dist() + fmt::format(" theta_m={:.17g} phi={:g}", theta, phi); };
        d_check.record(D_of<double>(dist, to<double>(m)), D_of<quad>(dist, to<quad>(m)), describe);
      }
    }
    std::vector<std::pair<glm::dvec3, double>> lambdas;  // ω and its double Λ, for G below
    for (double theta : angles) {
      for (double phi : phis) {
        const glm::dvec3 w = direction_from_degrees(theta, phi);
        auto describe = [&] { return describe_dist() + fmt::format(" theta={:.17g} phi={:g}", theta, phi); };
        const double ld = lambda_of<double>(dist, to<double>(w));
        const quad lq = lambda_of<quad>(dist, to<quad>(w));
        if (std::isinf(ld) && isinfq(lq)) {
          lambda_check.record(0.0, quad(0), describe);  // both +∞ on the horizon: agreement
        } else {
          lambda_check.record(ld, lq, describe);
        }
        g1_check.record(optics::smith_G1(ld), optics::smith_G1(lq), describe);
      }
    }
    // Pairs (ωi, ωo): near-specular (the highlight), retro (ωi = ωo), and general.
    for (double theta_i : {0.0, 1e-6, 30.0, 60.0, 85.0, 89.9, 89.9999}) {
      const glm::dvec3 wi = direction_from_degrees(theta_i, 10.0);
      for (double offset_rad : {0.0, 1e-12, 1e-9, 1e-6, 1e-4 * dist.alpha_x, dist.alpha_x}) {
        std::vector<glm::dvec3> outgoing = {
            direction_from_spherical(std::min(radians_from_degrees(theta_i) + offset_rad, kPi / 2),
                                     radians_from_degrees(190.0)),  // near the mirror direction
            wi,                                                      // retro-reflection
            direction_from_degrees(45.0, 100.0)};
        for (const glm::dvec3& wo : outgoing) {
          const auto hd = half_vector<double>(wi, wo);
          const auto hq = half_vector<quad>(wi, wo);
          auto describe = [&] {
            return describe_dist() + fmt::format(" wi=({:.17g},{:.17g},{:.17g}) wo=({:.17g},{:.17g},{:.17g})", wi.x,
                                                 wi.y, wi.z, wo.x, wo.y, wo.z);
          };
          if (!gaussian || offset_rad == 0.0)
            d_half_check.record(D_of<double>(dist, hd), D_of<quad>(dist, hq), describe);
          vcavity_check.record(vcavity_of<double>(wi, wo, hd), vcavity_of<quad>(wi, wo, hq), describe);
          if (gaussian) continue;  // Gaussian Λ covered above; the pairs would repeat its cost
          const double li = lambda_of<double>(dist, to<double>(wi)), lo = lambda_of<double>(dist, to<double>(wo));
          const quad qi = lambda_of<quad>(dist, to<quad>(wi)), qo = lambda_of<quad>(dist, to<quad>(wo));
          separable_check.record(optics::smith_separable_G(li, lo), optics::smith_separable_G(qi, qo), describe);
          correlated_check.record(optics::smith_correlated_G(li, lo), optics::smith_correlated_G(qi, qo), describe);
        }
      }
    }
  }
  for (const auto* check : {&d_check, &d_half_check, &lambda_check, &g1_check, &vcavity_check, &separable_check,
                            &correlated_check})
    report.formulas.push_back(check->result());
}

}  // namespace gonio::stability
