// Backend resolution for a run (auto/cpu/mpi/cuda against the ranks of the job); the stub MPI entry without MPI.
#include "horizon/diffusion/distributed.hpp"

#include <fmt/format.h>

#include <csignal>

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

void conclude_run(nlohmann::json& summary, const std::string& failure, int sig, std::int64_t done, double t_end,
                  std::string& checkpoint_file, std::int64_t checkpoint_step, std::int64_t checkpoint_every,
                  const std::function<void(std::int64_t, const std::string&)>& checkpoint,
                  const std::function<void(std::int64_t, double)>& write_output) {
  if (!failure.empty()) {
    std::string reason = failure;
    summary["status"] = "failed";
    summary["exit_code"] = int(kExitRuntime);
    summary["failed_at_step"] = done;
    if (!checkpoint_file.empty()) {
      summary["last_good_checkpoint"] = checkpoint_file;
      summary["last_good_step"] = checkpoint_step;
      reason += fmt::format("; the last good checkpoint is {} (step {})", checkpoint_file, checkpoint_step);
    } else if (checkpoint_every > 0) {
      reason += "; no checkpoint was written before the failure";
    }
    summary["reason"] = reason;
  } else if (sig) {
    checkpoint_file = "checkpoint_interrupted.h5";
    checkpoint(done, checkpoint_file);
    summary["status"] = "interrupted";
    summary["exit_code"] = sig == SIGINT ? int(kExitSigint) : int(kExitSigterm);
  } else {
    summary["status"] = "completed";
    write_output(done, t_end);
    if (checkpoint_every > 0 && done % checkpoint_every != 0) {
      checkpoint_file = fmt::format("checkpoint_{:06d}.h5", done);
      checkpoint(done, checkpoint_file);
    }
  }
}

#ifndef HORIZON_WITH_MPI
nlohmann::json run_mpi(const DiffusionRun&, const OutputDir&, const RunOptions&) {
  throw RuntimeError(backend_unavailable_reason(Backend::mpi));
}
#endif

}  // namespace horizon
