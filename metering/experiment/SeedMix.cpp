#include "metering/experiment/SeedMix.hpp"

#include "dem/Types.hpp"
#include "metering/scenario/Scenario.hpp"
#include "metering/io/ParseNumber.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace seeddem::metering::experiment {

using dem::InputError;

MixWeights parseMix(const std::string& text, const std::string& option) {
  const std::string where = option + " '" + text + "': ";
  const std::string expected = " (expected H:P:S weights of horse-tooth:prism:spherical, e.g. 43:12:10, or a shape name)";
  if (const auto s = dem::parseSeedShape(text)) {
    MixWeights w{0.0, 0.0, 0.0};
    for (size_t k = 0; k < 3; ++k)
      if (kMixShapes[k] == *s) w[k] = 1.0;
    return w;
  }
  std::vector<std::string> parts;
  std::string cur;
  for (char c : text) {
    if (c == ':' || c == ',') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  parts.push_back(cur);
  if (parts.size() != 3) throw InputError(where + "needs three weights, got " + std::to_string(parts.size()) + expected);
  MixWeights w{};
  for (size_t k = 0; k < 3; ++k) {
    std::string p = parts[k];
    p.erase(0, p.find_first_not_of(" \t"));
    p.erase(p.find_last_not_of(" \t") + 1);
    const auto n = io::parseFiniteNumber(p);
    if (!n) throw InputError(where + "'" + p + "' is not a number" + expected);
    const double v = *n;
    if (v < 0.0) throw InputError(where + "weight '" + p + "' is negative" + expected);
    w[k] = v;
  }
  if (!(w[0] + w[1] + w[2] > 0.0)) throw InputError(where + "the weights sum to zero" + expected);
  return w;
}

std::string mixText(const MixWeights& w) {
  int nonzero = 0;
  size_t which = 0;
  for (size_t k = 0; k < 3; ++k)
    if (w[k] > 0.0) ++nonzero, which = k;
  if (nonzero == 1) return std::string(dem::toString(kMixShapes[which]));
  std::ostringstream s;
  s << w[0] << ':' << w[1] << ':' << w[2];
  return s.str();
}

std::vector<dem::SeedShape> shapeSequence(long count, const MixWeights& w, dem::Rng& rng) {
  std::vector<dem::SeedShape> out;
  const std::vector<long> counts = apportion(count, std::vector<double>(w.begin(), w.end()));
  for (size_t k = 0; k < 3; ++k) out.insert(out.end(), static_cast<size_t>(counts[k]), kMixShapes[k]);
  for (size_t k = out.size(); k > 1; --k) std::swap(out[k - 1], out[static_cast<size_t>(rng.uniformInt(k))]);
  return out;
}

}  // namespace seeddem::metering::experiment
