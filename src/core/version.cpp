// Version string from the CMake project version.
#include "horizon/core/version.hpp"

#include "horizon_version.hpp"

namespace horizon {
std::string version() { return HORIZON_VERSION_STRING; }
}  // namespace horizon
