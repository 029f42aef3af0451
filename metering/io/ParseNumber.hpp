#pragma once
// A whole string as one finite number, for command-line values ("43:12:10",
// "20:80"): nothing before or after it, no inf/nan. Callers say what was
// expected in their own message.
#include <cmath>
#include <optional>
#include <string>

namespace seeddem::metering::io {

inline std::optional<double> parseFiniteNumber(const std::string& text) {
  size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace seeddem::metering::io
