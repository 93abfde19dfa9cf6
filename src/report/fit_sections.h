#pragma once
// The report's model-fit sections: the ranking of each fit with its plots, how far each model
// moves from single-bounce to all-bounce data, and the known-answer check for V-cavity samples.
#include "fit/fit.h"

#include <filesystem>
#include <string>

namespace gonio::report {

// The fit's ranking tables and plots, written into `directory` (linked from the report as `folder`).
std::string fit_section(const fit::FitReport& report, const fit::MeasurementTable& table,
                        const std::filesystem::path& directory, const std::string& folder);

// For each model: the fit to single-bounce data against the fit to all bounces.
std::string multiple_bounce_section(const fit::FitReport& single, const fit::FitReport& all);

// The known-answer table for a V-cavity sample with known D and α: the single-bounce BRDF is
// exactly Cook-Torrance with the V-cavity G (Heitz 2014), so the fits of the models with that D
// and G must give back α within their reported uncertainty. "" for any other sample or without a
// known material (an unknown index would leave F to the fit).
std::string known_answer_section(const std::string& spec, const std::string& material,
                                 const fit::FitReport& single);

}  // namespace gonio::report
