#include "campaign/hemisphere_plot.h"

#include "core/conventions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace gonio::campaign {
namespace {

constexpr double kMaxArcStepDeg = 2.0;  // a cell's arcs are drawn as chords no longer than this

// One annular sector as a closed polygon in gnuplot's polar coordinates (φ, θ), after its comment line.
std::string cell_polygon(double theta_deg, double phi_deg, double value, const HemisphereMap& map) {
  const double theta_inner = std::max(0.0, theta_deg - map.theta_half_step_deg);
  const double theta_outer = theta_deg + map.theta_half_step_deg;
  const double phi_first = phi_deg - map.phi_half_step_deg, phi_width = 2.0 * map.phi_half_step_deg;
  const int chords = std::max(1, int(std::ceil(phi_width / kMaxArcStepDeg)));
  std::string text = fmt::format("# cell {} {} {}\n", theta_deg, phi_deg, value);
  for (int k = 0; k <= chords; ++k)
    text += fmt::format("{} {} {}\n", phi_first + phi_width * k / chords, theta_inner, value);
  for (int k = chords; k >= 0; --k)
    text += fmt::format("{} {} {}\n", phi_first + phi_width * k / chords, theta_outer, value);
  return text + "\n";  // a blank line ends the polygon
}

// The polar frame: φ labels round the rim, θ circles every 30° labelled along one radius.
std::string polar_frame() {
  std::string frame =
      "set polar\nset angles degrees\nset size ratio -1\n"
      "set lmargin at screen 0.06\nset rmargin at screen 0.80\n"
      "unset border\nunset xtics\nunset ytics\nunset raxis\nset border polar\nset rrange [0:90]\n"
      "set rtics 0,30,90 format \"\" scale 0\nset ttics 0,45,315 format \"%g°\" font \",10\"\n"
      "set grid polar 45 lt 1 lc rgb \"#606060\" lw 0.5 front\n"
      "set xlabel \"radius θ_r (0° centre, 90° rim), angle φ_r\" offset 0,-0.5\n"
      "set style textbox opaque noborder\n";
  constexpr double kThetaLabelPhiDeg = -67.5;  // between two φ grid lines, clear of the plane of incidence
  for (int theta = 30; theta <= 90; theta += 30) {
    const HemisphereMarker at{double(theta), kThetaLabelPhiDeg};
    frame += fmt::format("set label {} \"{}°\" at {:.6g},{:.6g} center front boxed font \",9\"\n", 10 + theta / 30,
                         theta, at.x(), at.y());
  }
  return frame;
}

// A marker: the symbol at its (x, y) on the map, its name in the key (text on the map would hide cells).
struct MarkerStyle {
  int point_type;
  const char* colour;
};

std::string marker_symbol(int tag, const HemisphereMarker& at, const MarkerStyle& style) {
  return fmt::format("set label {} \"\" at {:.6g},{:.6g} point pointtype {} pointsize 2.5 lw 3 lc rgb \"{}\" front\n",
                     tag, at.x(), at.y(), style.point_type, style.colour);
}

std::string marker_key_entry(const std::string& name, const MarkerStyle& style) {
  return fmt::format("NaN with points pointtype {} pointsize 2 lw 3 lc rgb \"{}\" title {}", style.point_type,
                     style.colour, io::gnuplot_quote(name));
}

constexpr MarkerStyle kLightStyle{6, "#00a000"}, kSpecularStyle{2, "#0050c0"};

}  // namespace

double HemisphereMarker::x() const { return theta_deg * std::cos(radians_from_degrees(phi_deg)); }
double HemisphereMarker::y() const { return theta_deg * std::sin(radians_from_degrees(phi_deg)); }

io::PlotJob hemisphere_plot(const std::filesystem::path& directory, const std::string& stem, const std::string& title,
                            const HemisphereMap& map, const HemisphereMarker& light) {
  const std::string header = "# " + title +
                             "\n# one polygon per cell (phi_r_deg theta_r_deg brdf_per_sr), each after a comment "
                             "naming the cell by its centre: cell theta_r_deg phi_r_deg brdf_per_sr\n";
  std::string measured = header, nothing_detected = header;
  bool any_measured = false, any_nothing_detected = false;
  for (std::size_t t = 0; t < map.theta_deg.size(); ++t)
    for (std::size_t p = 0; p < map.phi_deg.size(); ++p) {
      const double value = map.brdf_per_sr[t * map.phi_deg.size() + p];
      if (!std::isfinite(value)) continue;  // not measured: left blank
      const std::string cell = cell_polygon(map.theta_deg[t], map.phi_deg[p], std::max(value, 0.0), map);
      if (value > 0.0) {
        measured += cell;
        any_measured = true;
      } else {
        nothing_detected += cell;
        any_nothing_detected = true;
      }
    }

  std::string script = fmt::format("set title {}\n", io::gnuplot_quote(title)) + polar_frame();
  script += "set cblabel \"BRDF (1/sr)\"\nset logscale cb\nset format cb \"10^{%L}\"\n"
            "set palette defined (0 \"#000004\", 1 \"#3b0f70\", 2 \"#8c2981\", 3 \"#de4968\", 4 \"#fe9f6d\", "
            "5 \"#fcfdbf\")\n"
            "set colorbox user origin screen 0.86, screen 0.2 size screen 0.025, screen 0.6\n"
            "set style fill solid 1.0 noborder\n"
            "set key at screen 0.99,0.01 right bottom vertical box samplen 2 reverse Left\n";
  const HemisphereMarker specular{light.theta_deg, std::fmod(light.phi_deg + 180.0, 360.0)};
  script += marker_symbol(1, light, kLightStyle) + marker_symbol(2, specular, kSpecularStyle);
  std::string clauses;
  auto add = [&clauses](const std::string& clause) { clauses += (clauses.empty() ? "plot " : ", \\\n     ") + clause; };
  if (any_measured) add(fmt::format("\"{}.dat\" using 1:2:3 with filledcurves closed fc palette z notitle", stem));
  if (any_nothing_detected)
    add(fmt::format("\"{}_nothing_detected.dat\" using 1:2 with filledcurves closed fc rgb \"{}\" "
                    "title \"nothing detected (zero reading)\"",
                    stem, kNothingDetectedColour));
  if (!any_measured) script += "unset colorbox\n";
  add(marker_key_entry(fmt::format("light (θ_i = {:g}°, φ_i = {:g}°)", light.theta_deg, light.phi_deg), kLightStyle));
  add(marker_key_entry(fmt::format("specular (θ_r = {:g}°, φ_r = {:g}°)", specular.theta_deg, specular.phi_deg),
                       kSpecularStyle));
  add("NaN with filledcurves closed fc rgb \"white\" fs solid border lc rgb \"black\" title \"not measured\"");
  return io::PlotJob{directory,
                     stem,
                     {{stem + ".dat", measured}, {stem + "_nothing_detected.dat", nothing_detected}},
                     script + clauses + "\n",
                     io::png_terminal(860, 760)};
}

}  // namespace gonio::campaign
