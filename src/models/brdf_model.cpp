#include "models/brdf_model.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace gonio::models {

std::string parameter_names(const BrdfModel& model) {
  std::string names;
  for (const auto& spec : model.parameters()) names += (names.empty() ? "" : ", ") + spec.name;
  return names.empty() ? "(none)" : names;
}

quad Brdf::evaluate_quad(const glm::dvec3&, const glm::dvec3&) const {
  throw std::logic_error("this Brdf has no quad-precision formula (evaluate_quad)");
}

std::unique_ptr<Brdf> BrdfModel::bind(std::span<const double> parameter_values) const {
  const auto& specs = parameters();
  if (parameter_values.size() != specs.size()) {
    std::ostringstream message;
    message << "model " << label() << " takes " << specs.size() << " parameters (" << parameter_names(*this)
            << "), got " << parameter_values.size();
    throw std::invalid_argument(message.str());
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const double value = parameter_values[i];
    if (!std::isfinite(value) || value < specs[i].lower || value > specs[i].upper) {
      std::ostringstream message;
      message << "model " << label() << ": parameter " << specs[i].name << " = " << value << " is outside ["
              << specs[i].lower << ", " << specs[i].upper << "]";
      throw std::invalid_argument(message.str());
    }
  }
  return make_brdf(parameter_values);
}

double BrdfModel::evaluate(std::span<const double> parameter_values, const glm::dvec3& wi,
                           const glm::dvec3& wo) const {
  return bind(parameter_values)->evaluate(wi, wo);
}

std::vector<double> BrdfModel::default_parameters() const {
  std::vector<double> values;
  for (const auto& spec : parameters()) values.push_back(spec.default_value);
  return values;
}

std::size_t BrdfModel::parameter_index(const std::string& parameter_name) const {
  const auto& specs = parameters();
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].name == parameter_name) return i;
  throw std::invalid_argument("model " + label() + " has no parameter '" + parameter_name +
                              "'; valid parameters: " + parameter_names(*this));
}

std::vector<double> BrdfModel::parameters_from(const std::map<std::string, double>& given) const {
  std::vector<double> values = default_parameters();
  for (const auto& [parameter_name, value] : given) values[parameter_index(parameter_name)] = value;
  bind(values);  // bounds check with the model's own message
  return values;
}

std::string BrdfModel::label() const {
  const ChoiceValues selected = choices();
  if (selected.empty()) return name();
  std::string text = name() + "(";
  bool first = true;
  for (const auto& [choice, value] : selected) {
    text += (first ? "" : ", ") + choice + "=" + value;
    first = false;
  }
  return text + ")";
}

}  // namespace gonio::models
