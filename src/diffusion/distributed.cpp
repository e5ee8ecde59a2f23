// Backend resolution for a run (auto/cpu/mpi/cuda against the ranks of the job); the stub MPI entry without MPI.
#include "horizon/diffusion/distributed.hpp"

#include <fmt/format.h>

#include "horizon/core/errors.hpp"
#include "horizon/core/parallel.hpp"

namespace horizon {

Backend resolve_run_backend(const std::string& deck_value, const std::string& cli_value) {
  const std::string name = !cli_value.empty() ? cli_value : deck_value.empty() ? std::string("auto") : deck_value;
  const int ranks = parallel::size();
  if (name == "auto") return ranks > 1 ? Backend::mpi : Backend::cpu;
  Backend b = parse_backend(name);
  if (std::string why = backend_unavailable_reason(b); !why.empty()) throw InputError(why);
  if (b != Backend::mpi && ranks > 1)
    throw InputError(fmt::format("backend '{}' runs on one process, but this job has {} MPI ranks (use backend mpi, "
                                 "or run without mpirun)", name, ranks));
  return b;
}

#ifndef HORIZON_WITH_MPI
nlohmann::json run_mpi(const DiffusionRun&, const OutputDir&, const RunOptions&) {
  throw RuntimeError(backend_unavailable_reason(Backend::mpi));
}
#endif

}  // namespace horizon
