// Builds the corrosion system on a decomposition: Omega/Gamma, fictitious-node maps, the two kernel multipliers, the masks.
#include "horizon/corrosion/system.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "horizon/core/errors.hpp"

namespace horizon::corrosion {
namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

CorrosionSystem::CorrosionSystem(const CorrosionSpec& spec, std::unique_ptr<engine::Decomposition> decomposition,
                                 int threads)
    : spec_(spec), decomp_(std::move(decomposition)), threads_(threads) {
  const Grid& g = local();
  domain_ = decomp_->classify(spec.domain, spec.delta, threads);
  omega_count_ = reduction().sum(std::int64_t(domain_.omega.size()));
  if (omega_count_ == 0) throw RuntimeError("Omega holds no node: refine discretization.cells");
  constraints_ = std::make_unique<engine::Constraints>(g, spec.domain, domain_, spec.boundary, spec.delta, spec.mat.K,
                                                       threads);
  exchange_ = decomp_->exchange(constraints_->read_nodes());
  conv_ = decomp_->convolution(threads, spec.planner, true);  // plan before any array is filled
  const double scale = global().cell_volume() / double(global().nodes());
  const Kernels k = spec.kernels;
  md_ = conv_->transform_real([&](double* out) {
    sample_radial(global(), owned(), [&](double r) { return k.diffusion(r); }, out);
  });
  mc_ = conv_->transform_real([&](double* out) {
    sample_radial(global(), owned(), [&](double r) { return k.dissolution(r); }, out);
  });
  for (double& v : md_) v *= scale;
  for (double& v : mc_) v *= scale;

  const Grid& o = owned();
  const std::int64_t nx = o.cells[0], px = o.padded_x(), nrows = o.cells[1] * o.cells[2], off = offset();
  for (std::int64_t r = 0; r < nrows; ++r) {
    rows_.push_back(off + r * px);
    rows_.push_back(off + r * px + nx);
  }
  flags_.assign(std::size_t(g.padded_size()), 0);
  corroded_at_.assign(std::size_t(g.padded_size()), -1.0);
  const double tol = 1e-9 * std::min({g.spacing[0], g.dim > 1 ? g.spacing[1] : g.spacing[0],
                                      g.dim > 2 ? g.spacing[2] : g.spacing[0]});
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        std::uint8_t f = 0;
        if (domain_.kind[std::size_t(n)] == engine::NodeKind::omega) f |= kOmega;
        if (spec.sample.contains(engine::node_point(g, i, j, l), g.dim, tol)) f |= kSample;
        flags_[std::size_t(n)] = f;
      }
  // The sample's top along the depth axis, and each owned row's depth below it (2D/3D: constant along an x run).
  const int ax = spec.depth_axis();
  double top = -std::numeric_limits<double>::infinity();
  for (std::int64_t r = 0; r < nrows; ++r)
    for (std::int64_t n = rows_[std::size_t(2 * r)]; n < rows_[std::size_t(2 * r + 1)]; ++n) {
      if (!(flags_[std::size_t(n)] & kSample)) continue;
      const std::int64_t px2 = g.padded_x();
      const std::array<std::int64_t, 3> idx{n % px2, (n / px2) % g.cells[1], n / px2 / g.cells[1]};
      top = std::max(top, g.coord(ax, idx[std::size_t(ax)]));
    }
  top_ = reduction().max(top);
  if (!std::isfinite(top_)) throw RuntimeError("the sample holds no node: refine discretization.cells or enlarge sample.box");
  if (g.dim > 1)
    for (std::int64_t r = 0; r < nrows; ++r) {
      const std::int64_t n = rows_[std::size_t(2 * r)], px2 = g.padded_x();
      const std::int64_t q = g.dim == 3 ? n / px2 / g.cells[1] : (n / px2) % g.cells[1];
      row_depth_.push_back(top_ - g.coord(ax, q));
    }
}

Tally CorrosionSystem::reduce(const TallySums& t) const {
  const double dv = global().cell_volume();
  double sums[2] = {t.ms * dv, t.ml * dv};
  reduction().sum(sums, 2);
  std::int64_t counts[2] = {t.solid, t.sat};
  reduction().sum(counts, 2);
  double mx[2] = {t.deep, t.lmax};
  reduction().max(mx, 2);
  Tally out;
  out.mass_solid = sums[0];
  out.mass_liquid = sums[1];
  out.mass_omega = sums[0] + sums[1];
  out.solid_nodes = counts[0];
  out.saturated = counts[1];
  out.deepest = mx[0];
  out.liquid_max = mx[1];
  return out;
}

void CorrosionSystem::constrain(double* C, double t) {
  constraints_->set_time(t);
  if (exchange_) exchange_->exchange(C);
  constraints_->apply(C);
}

void CorrosionSystem::update_outside_masks(const double* C, double t) {
  const double cs = spec_.mat.C_sat;
  for (const auto* list : {&domain_.gamma, &domain_.gap})
    for (std::int64_t n : *list) {
      std::uint8_t& f = flags_[std::size_t(n)];
      if (!(f & kLiquid) && C[n] < cs) {
        f |= kLiquid;
        if (f & kSample) corroded_at_[std::size_t(n)] = t;
      }
    }
}

std::int64_t CorrosionSystem::update_all_masks(const double* C, double t) {
  const double cs = spec_.mat.C_sat;
  std::int64_t turned = 0;
  const std::int64_t nr = std::int64_t(rows_.size() / 2);
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : turned)
  for (std::int64_t r = 0; r < nr; ++r)
    for (std::int64_t n = rows_[std::size_t(2 * r)]; n < rows_[std::size_t(2 * r + 1)]; ++n) {
      std::uint8_t& f = flags_[std::size_t(n)];
      if (!(f & kLiquid) && C[n] < cs) {
        f |= kLiquid;
        if (f & kSample) {
          corroded_at_[std::size_t(n)] = t;
          ++turned;
        }
      }
    }
  return turned;
}

void CorrosionSystem::convolve(double* field, const double* m) {
  const double t0 = now();
  double* p = field + offset();
  conv_->convolve(p, p, m);
  fft_seconds += now() - t0;
  ++r2c;
  ++c2r;
}

void CorrosionSystem::convolve_pair(double* field1, const double* m1, double* field2, const double* m2) {
  const double t0 = now();
  double* p = field1 + offset();
  conv_->convolve_pair(p, p, m1, field2 + offset(), m2);
  fft_seconds += now() - t0;
  ++r2c;
  c2r += 2;
}

std::unique_ptr<engine::Decomposition> make_decomposition(const CorrosionSpec& spec) {
  if (spec.backend != engine::Backend::mpi) return engine::make_serial_decomposition(spec.grid);
  return engine::make_slab_decomposition(spec.grid,
                                         engine::mirror_reach_planes(spec.grid, spec.domain, spec.boundary, spec.delta));
}

nlohmann::json CorrosionSystem::step_cost() const {
  nlohmann::json h = exchange_ ? exchange_->report() : nlohmann::json::object();
  std::int64_t v[2] = {h.value("halo_values_received", std::int64_t(0)), h.value("halo_exchanges", std::int64_t(0))};
  reduction().sum(v, 2);
  const std::int64_t ranks = std::max(1, reduction().size());
  return {{"halo_values_per_exchange", v[0]},  // values received per exchange, summed over the ranks
          {"halo_exchanges", v[1] / ranks},
          {"halo_seconds_max", reduction().max(h.value("halo_seconds", 0.0))},
          {"fft_seconds_max", reduction().max(fft_seconds)},
          {"fft_pairs", 0.5 * double(r2c + c2r)}};
}

}  // namespace horizon::corrosion
