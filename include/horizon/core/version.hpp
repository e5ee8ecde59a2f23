// The library's version string.
#pragma once
#include <string>

namespace horizon {
/// e.g. "0.1.0".
std::string version();
}  // namespace horizon
