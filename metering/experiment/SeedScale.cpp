#include "metering/experiment/SeedScale.hpp"

#include "dem/Types.hpp"
#include "metering/experiment/SeedMix.hpp"

#include <cmath>
#include <sstream>

namespace seeddem::metering::experiment {

int mixIndex(dem::SeedShape shape) {
  for (size_t k = 0; k < kMixShapes.size(); ++k)
    if (kMixShapes[k] == shape) return static_cast<int>(k);
  throw dem::InputError("seed scale: unknown seed shape");
}

dem::SeedSizes SeedScale::apply(const dem::SeedSizes& in) const {
  dem::SeedSizes s = in;
  for (double* v : {&s.w1, &s.w2, &s.t1, &s.t2, &s.h, &s.d1, &s.d2}) *v *= size;
  const double t = thickness[static_cast<size_t>(mixIndex(s.shape))];
  switch (s.shape) {
    case dem::SeedShape::HorseTooth:
    case dem::SeedShape::Prism:
      s.t1 *= t;
      s.t2 *= t;
      break;
    case dem::SeedShape::Spheroid:
      s.d1 *= t;
      break;
  }
  return s;
}

void SeedScale::validate() const {
  auto check = [](double v, const std::string& what) {
    if (!std::isfinite(v) || v < 0.5 || v > 2.0) {
      std::ostringstream m;
      m << "seed scale: " << what << " must lie in [0.5, 2], got " << v;
      throw dem::InputError(m.str());
    }
  };
  check(size, "the size scale");
  for (size_t k = 0; k < thickness.size(); ++k)
    check(thickness[k], std::string("the thickness scale of ") + std::string(dem::toString(kMixShapes[k])));
}

nlohmann::json SeedScale::toJson() const { return {{"size", size}, {"thickness", thickness}}; }

}  // namespace seeddem::metering::experiment
