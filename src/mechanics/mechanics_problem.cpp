// `problem: mechanics`: wires the deck schema -> spec -> model (system, stepper, state) -> the engine's run loop.
#include <fmt/format.h>

#include "horizon/core/errors.hpp"
#include "horizon/core/limits.hpp"
#include "horizon/core/preflight.hpp"
#include "horizon/engine/restart.hpp"
#include "horizon/engine/run_loop.hpp"
#include "horizon/mechanics/model.hpp"

namespace horizon::mechanics {
namespace {

class MechanicsProblem final : public Problem, public preflight::Preflighted {
 public:
  explicit MechanicsProblem(const DeckNode& root) : spec_(read_spec(root)), deck_full_(YAML::Dump(root.yaml())) {}
  std::filesystem::path output_dir() const override { return spec_.output.dir; }
  const preflight::MemoryEstimate& memory_estimate() const override { return spec_.memory; }
  bool restartable() const override { return !spec_.steady(); }
  void check_run(const RunOptions& options) override { load_restart(options); }

  nlohmann::json run(const OutputDir& out, const RunOptions& options) override {
    load_restart(options);
    const int requested = options.threads > 0 ? options.threads : spec_.threads;
    const int threads = capped_threads(requested);
    Model model(spec_, threads, &out);
    engine::Schedule s;
    s.t_final = spec_.time.t_final;
    s.dt = spec_.time.dt;
    s.steady = spec_.steady() && !(spec_.time.dt < spec_.time.t_final);  // static: load steps when dt < t_final
    engine::set_output_times(s, spec_.output);
    std::optional<io::Checkpoint> restart = std::move(restart_);
    restart_.reset();
    nlohmann::json j = engine::run(model, s, out, model.system().reduction(), identity(options), restart, !options.quiet);
    j["dt"] = spec_.time.dt;
    j["threads_requested"] = requested;  // 0: all CPUs; summary "threads" is the count used
    return j;
  }

 private:
  engine::RunIdentity identity(const RunOptions& options) const {
    return {"mechanics", spec_.deck_identity, spec_.deck_resolved, deck_full_, options.overrides};
  }

  void load_restart(const RunOptions& options) {
    if (!options.restart || (restart_ && restart_path_ == *options.restart)) return;
    if (spec_.steady()) throw InputError("--restart: a static mechanics run has no checkpoints to continue");
    std::vector<std::string> ignored{"output", "backend", "threads", "time.t_final"};
    io::Checkpoint c = engine::read_restart(*options.restart, identity(options), ignored);
    const std::string where = fmt::format("--restart {}", options.restart->string());
    if (!c.arrays.count("ux") || !c.arrays.count("lambda"))
      throw InputError(where + ": not a mechanics checkpoint (/arrays/ux or /arrays/lambda is missing)");
    if (std::int64_t(c.arrays["ux"].size()) != spec_.grid.nodes())
      throw InputError(fmt::format("{}: the checkpoint holds {} values, the grid has {} nodes", where, c.arrays["ux"].size(),
                                   spec_.grid.nodes()));
    if (c.scalars["time"] > spec_.time.t_final * (1 + 1e-12))
      throw InputError(fmt::format("{}: the checkpoint is at t = {:.6g}, past time.t_final = {:.6g}", where,
                                   c.scalars["time"], spec_.time.t_final));
    restart_ = std::move(c);
    restart_path_ = *options.restart;
  }

  MechanicsSpec spec_;
  std::string deck_full_;
  std::optional<io::Checkpoint> restart_;
  std::optional<std::filesystem::path> restart_path_;
};

}  // namespace

std::unique_ptr<Problem> make_mechanics_problem(const DeckNode& root) { return std::make_unique<MechanicsProblem>(root); }

}  // namespace horizon::mechanics
