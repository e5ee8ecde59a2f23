// The output section's keys every physics shares (dir, every, interval, checkpoints, fields), read into its spec.
#pragma once
#include <fmt/format.h>

#include "horizon/core/deck.hpp"

namespace horizon::engine {

/// Reads output.dir (not empty), every, interval, times, checkpoint_every, checkpoint_interval, keep_checkpoints and
/// fields (their ranges and defaults come from the problem's schema) into `o`, any spec struct with those members; the
/// physics reads its own output keys (slices, pits, energy_every) after it. output.times must ascend strictly within
/// (0, t_final] (t_final: the run's end time, already read).
template <class Output>
void read_output_section(const DeckNode& out, Output& o, double t_final) {
  o.dir = out.string("dir");
  if (o.dir.empty()) out.fail_at("dir", "expected a directory name (not empty)");
  o.every = out.integer("every");
  o.interval = out.number("interval");
  if (out.has("times")) o.times = out.numbers("times");
  for (std::size_t i = 0; i < o.times.size(); ++i) {
    const double t = o.times[i];
    if (!(t > 0) || t > t_final * (1 + 1e-12))
      out.fail_at("times", fmt::format("expected times in (0, time.t_final = {:g}], got {:g} (entry {})", t_final, t, i));
    if (i > 0 && !(t > o.times[i - 1]))
      out.fail_at("times", fmt::format("expected ascending times, got {:g} after {:g} (entry {})", t, o.times[i - 1], i));
  }
  o.checkpoint_every = out.integer("checkpoint_every");
  o.checkpoint_interval = out.number("checkpoint_interval");
  o.keep_checkpoints = int(out.integer("keep_checkpoints"));
  o.fields = out.boolean("fields");
}

}  // namespace horizon::engine
