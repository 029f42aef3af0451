#include "dem/ContactModel.hpp"

namespace seeddem::dem {

std::optional<RollingModel> parseRollingModel(std::string_view name) {
  for (const auto& m : kRollingModels)
    if (m.name == name) return m.value;
  return std::nullopt;
}

std::string_view toString(RollingModel m) {
  for (const auto& r : kRollingModels)
    if (r.value == m) return r.name;
  return "?";
}

std::string rollingModelNames() {
  std::string s;
  for (const auto& m : kRollingModels) {
    if (!s.empty()) s += " | ";
    s += m.name;
  }
  return s;
}

}  // namespace seeddem::dem
