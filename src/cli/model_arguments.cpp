#include "cli/model_arguments.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace gonio::cli {

std::map<std::string, std::string> settings_from_tokens(const std::vector<std::string>& tokens) {
  std::map<std::string, std::string> settings;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const std::string& token = tokens[i];
    if (token.rfind("--", 0) != 0 || token.size() == 2)
      throw UsageError("unexpected argument '" + token + "' (model settings are --name value)");
    std::string name = token.substr(2), value;
    if (const auto equals = name.find('='); equals != std::string::npos) {
      value = name.substr(equals + 1);
      name = name.substr(0, equals);
    } else {
      if (i + 1 >= tokens.size()) throw UsageError("--" + name + " needs a value");
      value = tokens[++i];
    }
    if (!settings.emplace(name, value).second) throw UsageError("--" + name + " given twice");
  }
  return settings;
}

ConfiguredModel configure_model(const std::string& name, const std::map<std::string, std::string>& settings) {
  try {
    const models::ModelEntry& entry = models::model_entry(name);
    models::ChoiceValues choices;
    std::map<std::string, std::string> parameter_settings;
    for (const auto& [setting, value] : settings) {
      bool is_choice = false;
      for (const auto& choice : entry.choices) is_choice = is_choice || choice.name == setting;
      (is_choice ? choices[setting] : parameter_settings[setting]) = value;
    }
    ConfiguredModel configured;
    configured.model = entry.make(choices);
    std::map<std::string, double> values;
    for (const auto& [parameter, text] : parameter_settings) {
      std::string valid = models::parameter_names(*configured.model);
      for (const auto& choice : entry.choices) valid += ", " + choice.name;
      bool known = false;
      for (const auto& spec : configured.model->parameters()) known = known || spec.name == parameter;
      if (!known)
        throw UsageError("model " + name + " has no parameter --" + parameter + "; valid: " + valid);
      char* end = nullptr;
      const double value = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0') throw UsageError("--" + parameter + " '" + text + "' is not a number");
      if (!std::isfinite(value)) throw UsageError("--" + parameter + " " + text + " is not a finite number");
      values[parameter] = value;
    }
    configured.parameters = configured.model->parameters_from(values);
    return configured;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

nlohmann::json parameters_json(const ConfiguredModel& configured) {
  nlohmann::json parameters = nlohmann::json::object();
  const auto& specs = configured.model->parameters();
  for (std::size_t i = 0; i < specs.size(); ++i) parameters[specs[i].name] = configured.parameters[i];
  return parameters;
}

}  // namespace gonio::cli
