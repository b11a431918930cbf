// Parses a user's JSON document; a syntax error becomes an InputError naming
// the file (shared by the camera and transfer-function readers).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "tetvr/types.hpp"

namespace tetvr::io {

inline nlohmann::json parseJson(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(source + ": invalid JSON: " + e.what());
  }
}

}  // namespace tetvr::io
