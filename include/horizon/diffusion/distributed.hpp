// The validated diffusion deck handed to the MPI slab engine (src/mpi/), and the backend a run uses.
#pragma once
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/expression.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/diffusion/backend.hpp"
#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/grid.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/stepper.hpp"

namespace horizon {

/// Everything DiffusionProblem::read validated, by value.
struct DiffusionRun {
  diffusion::Grid grid;
  diffusion::DomainSpec domain;
  diffusion::BoundarySpec boundary;
  diffusion::Kernel kernel{diffusion::KernelType::conic, 1.0};
  double nu = 1, delta = 0;
  std::optional<diffusion::NonlinearSpec> nonlinear;
  std::optional<Expression> source, exact;
  Expression initial{"0", diffusion::node_variables()};
  bool direct = false;
  diffusion::Planner planner = diffusion::Planner::measure;
  diffusion::ConstraintMethod method = diffusion::ConstraintMethod::ec;
  double penalty = 0;
  std::string integrator = "euler";  ///< the deck's time.integrator (the MPI engine runs euler and rk4)
  double dt = 0, dt_limit = 0;
  std::int64_t steps = 0;
  std::vector<std::array<double, 3>> probes;
  std::int64_t every = 0, checkpoint_every = 0;
  bool fields = true;
  int threads = 0;
  std::string deck_text;  ///< the checkpoint identity (resolved deck without output and backend)
  double t_final = 0;     ///< the end time (the blow-up bound counts t_final max|source|)
  std::string dt_advice;  ///< what a blow-up message says about the step size (DiffusionProblem::dt_advice)
  std::vector<std::string> skipped;  ///< deck outputs the MPI engine does not produce (reported, not silent)
};

/// The backend of one run: `--backend` (cli, when not empty) over the deck's `backend` (auto|cpu|mpi|cuda).
/// auto: mpi when this process is one of several MPI ranks, else cpu. Throws InputError for a backend that is
/// not compiled in, and for cpu/cuda in a job of several ranks (each rank would run the whole problem).
Backend resolve_run_backend(const std::string& deck_value, const std::string& cli_value);

/// How a run of the serial or the MPI engine ends, after its time loop stopped at step `done` (time t_end):
///  failed (`failure` not empty): status failed, exit code 1, the step, and the last good checkpoint
///    (`checkpoint_file`, "" when none was written, at `checkpoint_step`), which the reason names as well;
///    nothing more is written;
///  interrupted (`sig` not 0): `checkpoint_interrupted.h5` is written, status interrupted, exit code 130/143;
///  completed: the final output, and a final checkpoint when `checkpoint_every` > 0 and step `done` has none.
/// `checkpoint(step, file)` and `write_output(step, t)` are the engine's own writers; `checkpoint_file` is updated.
void conclude_run(nlohmann::json& summary, const std::string& failure, int sig, std::int64_t done, double t_end,
                  std::string& checkpoint_file, std::int64_t checkpoint_step, std::int64_t checkpoint_every,
                  const std::function<void(std::int64_t, const std::string&)>& checkpoint,
                  const std::function<void(std::int64_t, double)>& write_output);

/// Runs the deck on the ranks of MPI_COMM_WORLD (slabs along the slowest axis); the summary is complete on
/// rank 0. Without HORIZON_WITH_MPI it throws RuntimeError.
nlohmann::json run_mpi(const DiffusionRun& run, const OutputDir& out, const RunOptions& options);

}  // namespace horizon
