#pragma once
// The error a campaign file's text makes parse_campaign throw, for the tests of bad files.
#include "campaign/campaign.h"

#include <filesystem>
#include <stdexcept>
#include <string>

namespace gonio::testing {

// The message, or "(no error)" if the text parses.
inline std::string campaign_parse_error(const std::string& text, const std::filesystem::path& file) {
  try {
    campaign::parse_campaign(text, file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace gonio::testing
