// Backend names and availability; the CUDA queries are stubs unless the CUDA backend is compiled in (src/cuda/).
#include "horizon/diffusion/backend.hpp"

#include <fmt/format.h>

#include "horizon/core/errors.hpp"

namespace horizon {

const std::vector<std::string>& backend_names() {
  static const std::vector<std::string> names = {"cpu", "mpi", "cuda"};
  return names;
}

bool backend_compiled(Backend b) {
  switch (b) {
    case Backend::cpu: return true;
    case Backend::mpi:
#ifdef HORIZON_HAVE_MPI
      return true;
#else
      return false;
#endif
    case Backend::cuda:
#ifdef HORIZON_HAVE_CUDA
      return true;
#else
      return false;
#endif
  }
  return false;
}

std::vector<std::string> compiled_backends() {
  std::vector<std::string> out;
  for (const auto& n : backend_names())
    if (backend_compiled(parse_backend(n))) out.push_back(n);
  return out;
}

Backend parse_backend(const std::string& name) {
  if (name == "cpu") return Backend::cpu;
  if (name == "mpi") return Backend::mpi;
  if (name == "cuda") return Backend::cuda;
  throw InputError(fmt::format("backend '{}': unknown (expected one of: {})", name, fmt::join(backend_names(), ", ")));
}

std::string backend_name(Backend b) {
  switch (b) {
    case Backend::cpu: return "cpu";
    case Backend::mpi: return "mpi";
    case Backend::cuda: return "cuda";
  }
  return "?";
}

std::string backend_unavailable_reason(Backend b) {
  if (backend_compiled(b)) return "";
  const char* option = b == Backend::mpi ? "HORIZON_ENABLE_MPI" : "HORIZON_ENABLE_CUDA";
  return fmt::format("backend '{}' is not compiled into this horizon (rebuild with -D{}=ON; compiled in: {})",
                     backend_name(b), option, fmt::join(compiled_backends(), ", "));
}

#ifndef HORIZON_HAVE_CUDA
int cuda_device_count(std::string* why) {
  if (why) *why = "the CUDA backend is not compiled in";
  return 0;
}
std::string cuda_device_description() { return ""; }
#endif

}  // namespace horizon
