#include "metering/WallFactory.hpp"

namespace seeddem::metering {

std::unique_ptr<dem::Wall> makeMeshWall(const WallSpec& w) {
  throw dem::InputError(w.where + ": mesh walls are not available in this build yet (" + w.file.string() + ")");
}

}  // namespace seeddem::metering
