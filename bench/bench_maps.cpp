// Google Benchmark: the fictitious-node maps of a sphere applied compact (engine::StencilMaps) and flat, side by side.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <vector>

#include "horizon/engine/constraints.hpp"
#include "horizon/geometry/classify.hpp"
#include "horizon/geometry/fictitious.hpp"
#include "horizon/geometry/primitives.hpp"

namespace {

using horizon::Grid;
namespace engine = horizon::engine;
namespace geometry = horizon::geometry;

// A sphere of radius 0.5 in [-0.8, 0.8]^3, delta = 4h, Dirichlet u = x + 2y on its surface: 312k Gamma nodes at 256^3.
struct SphereMaps {
  Grid g;
  engine::Domain d;
  std::unique_ptr<engine::Constraints> c;
  engine::StencilMaps::Flat flat;
  std::vector<double> u;
  explicit SphereMaps(std::int64_t n) {
    g.dim = 3;
    for (int a = 0; a < 3; ++a) {
      g.cells[std::size_t(a)] = n;
      g.lo[std::size_t(a)] = -0.8;
      g.spacing[std::size_t(a)] = 1.6 / double(n);
    }
    const double delta = 4 * g.spacing[0];
    geometry::Sphere s(3, {0, 0, 0}, 0.5, "ball");
    d = geometry::classify(g, s, delta, 1);
    geometry::BoundaryRegion r;
    r.label = "surface";
    r.value = horizon::Expression("x + 2*y", geometry::boundary_variables());
    c = std::make_unique<engine::Constraints>(geometry::make_constraints(g, d, s, {r}, delta, 1.0, {}, 1));
    c->set_time(0);
    flat = c->flat_maps();
    u.resize(std::size_t(g.padded_size()));
    for (std::size_t i = 0; i < u.size(); ++i) u[i] = 1e-3 * double(i % 1000);
  }
};

SphereMaps& sphere(std::int64_t n) {
  static std::map<std::int64_t, std::unique_ptr<SphereMaps>> cache;
  auto& p = cache[n];
  if (!p) p = std::make_unique<SphereMaps>(n);
  return *p;
}

// The compact maps as Constraints applies them (one thread).
void BM_MapsCompact(benchmark::State& st) {
  SphereMaps& m = sphere(st.range(0));
  for (auto _ : st) {
    m.c->maps().apply(m.c->offsets().data(), m.u.data(), static_cast<double*>(nullptr), 1);
    benchmark::DoNotOptimize(m.u.data());
  }
  st.counters["gamma"] = double(m.c->gamma_size());
  st.counters["bytes_per_gamma"] = double(m.c->bytes()) / double(m.c->gamma_size());
  st.SetItemsProcessed(st.iterations() * std::int64_t(m.c->gamma_size()));
}

// The same maps flat (8 B index + 8 B weight per term, 8 B pointer and offset per node), the format before.
void BM_MapsFlat(benchmark::State& st) {
  SphereMaps& m = sphere(st.range(0));
  const auto& gm = m.c->gamma_nodes();
  const auto& c = m.c->offsets();
  for (auto _ : st) {
    for (std::size_t k = 0; k < gm.size(); ++k) {
      double v = c[k];
      for (std::int64_t q = m.flat.ptr[k]; q < m.flat.ptr[k + 1]; ++q)
        v += m.flat.w[std::size_t(q)] * m.u[std::size_t(m.flat.idx[std::size_t(q)])];
      m.u[std::size_t(gm[k])] = v;
    }
    benchmark::DoNotOptimize(m.u.data());
  }
  st.counters["gamma"] = double(gm.size());
  st.counters["bytes_per_gamma"] =
      double(8 * (2 * gm.size() + m.flat.ptr.size() + m.flat.idx.size() + m.flat.w.size())) / double(gm.size());
  st.SetItemsProcessed(st.iterations() * std::int64_t(gm.size()));
}

}  // namespace

BENCHMARK(BM_MapsCompact)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MapsFlat)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond);
