// GPU tests (label gpu) of `problem: mechanics` on `backend: cuda`: the cuFFT convolution against serial FFTW, the
// operator's force and energy cpu vs cuda, and the glass-branching example cpu vs cuda (double: 1e-12 relative).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/engine/cuda_convolution.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/io/checkpoint.hpp"
#include "horizon/mechanics/operator.hpp"
#include "horizon/mechanics/spec.hpp"
#include "support/device_cases.hpp"
#include "support/run_deck.hpp"

using namespace horizon;
using namespace horizon::testing;

namespace {

// Minimum-image offset of node i along axis a (as the operator samples its kernels).
double offset(const Grid& g, int a, std::int64_t i) {
  const std::int64_t n = g.cells[std::size_t(a)];
  return double(i <= n / 2 ? i : i - n) * g.spacing[std::size_t(a)];
}

// Fills the padded array `b` with k(x, y, z) at the minimum-image offsets (padding left as it is: zero).
template <class F>
void sample(const Grid& g, double* b, F&& k) {
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i)
        b[g.padded_index(i, j, l)] = k(offset(g, 0, i), g.dim > 1 ? offset(g, 1, j) : 0.0, g.dim > 2 ? offset(g, 2, l) : 0.0);
}

// max |a - b| / max |b| over the real nodes of padded arrays (rel_diff_real) or over n values (rel_diff_values).
template <class T>
double rel_diff_real(const Grid& g, const T* a, const T* b) {
  double d = 0, m = 0;
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        d = std::max(d, std::abs(double(a[n]) - double(b[n])));
        m = std::max(m, std::abs(double(b[n])));
      }
  return d / (m > 0 ? m : 1);
}
template <class A, class B>
double rel_diff_values(std::int64_t n, const A* a, const B* b) {
  double d = 0, m = 0;
  for (std::int64_t q = 0; q < n; ++q) {
    d = std::max(d, std::abs(double(a[q]) - double(b[q])));
    m = std::max(m, std::abs(double(b[q])));
  }
  return d / (m > 0 ? m : 1);
}

// forward, backward (of a Hermitian spectrum: r2c(x) times an even kernel's real symbol), convolve, transform_real and
// transform_imag of the cuFFT backend against serial FFTW on grid g, to `tol` relative.
template <class T>
void convolution_matches_serial(const Grid& g, double tol) {
  const std::string name = std::string(sizeof(T) == 8 ? "double " : "float ") + std::to_string(g.dim) + "D " +
                           std::to_string(g.cells[0]) + "x" + std::to_string(g.cells[1]) + "x" + std::to_string(g.cells[2]);
  auto cpu = engine::make_serial_convolution<T>(g, 1, engine::Planner::estimate);
  auto gpu = engine::make_cuda_convolution<T>(g);
  ASSERT_EQ(gpu->spectral_size(), cpu->spectral_size()) << name;
  ASSERT_EQ(gpu->spectrum_values(), cpu->spectrum_values()) << name;
  ASSERT_EQ(gpu->local().padded_size(), g.padded_size()) << name;
  const std::int64_t np = g.padded_size(), ns = cpu->spectral_size(), sv = cpu->spectrum_values();

  std::mt19937 rng(11u + unsigned(g.cells[0] + 7 * g.cells[1] + 31 * g.cells[2]));
  std::uniform_real_distribution<double> U(-1, 1);
  engine::BasicAlignedBuffer<T> x(sv);
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) x[g.padded_index(i, j, l)] = T(U(rng));

  // transform_real / transform_imag: an even and an odd kernel.
  auto even = [&](double* b) { sample(g, b, [](double a, double c, double e) { return std::exp(-8 * (a * a + c * c + e * e)); }); };
  auto odd = [&](double* b) { sample(g, b, [](double a, double c, double e) { return a * std::exp(-8 * (a * a + c * c + e * e)); }); };
  const std::vector<double> mc = cpu->transform_real(even), mg = gpu->transform_real(even);
  ASSERT_EQ(mg.size(), std::size_t(ns)) << name;
  const double d_re = rel_diff_values(ns, mg.data(), mc.data());
  EXPECT_LE(d_re, tol) << name << " transform_real";
  const std::vector<double> ic = cpu->transform_imag(odd), ig = gpu->transform_imag(odd);
  ASSERT_EQ(ig.size(), std::size_t(ns)) << name;
  const double d_im = rel_diff_values(ns, ig.data(), ic.data());
  EXPECT_LE(d_im, tol) << name << " transform_imag";

  // forward (separate arrays; and in place on the cuda side).
  engine::BasicAlignedBuffer<T> sc(sv), sg(sv), sgi(sv);
  cpu->forward(x.data(), sc.data());
  gpu->forward(x.data(), sg.data());
  std::copy(x.data(), x.data() + np, sgi.data());
  gpu->forward(sgi.data(), sgi.data());
  const double d_fw = rel_diff_values(2 * ns, sg.data(), sc.data());
  EXPECT_LE(d_fw, tol) << name << " forward";
  EXPECT_LE(rel_diff_values(2 * ns, sgi.data(), sc.data()), tol) << name << " forward in place";

  // backward of a Hermitian spectrum (the CPU's forward times the even symbol), separate arrays and in place.
  std::vector<T> m(static_cast<std::size_t>(ns));
  for (std::int64_t q = 0; q < ns; ++q) m[std::size_t(q)] = T(mc[std::size_t(q)] / double(g.nodes()));
  engine::BasicAlignedBuffer<T> bc(sv), bg(sv), og(sv);
  for (std::int64_t q = 0; q < ns; ++q)
    for (int c = 0; c < 2; ++c) bc[2 * q + c] = bg[2 * q + c] = sc[2 * q + c] * m[std::size_t(q)];
  cpu->backward(bc.data(), bc.data());
  gpu->backward(bg.data(), og.data());
  const double d_bw = rel_diff_real(g, og.data(), bc.data());
  EXPECT_LE(d_bw, tol) << name << " backward";
  // round trip: backward(forward(x)) = N x
  std::copy(sc.data(), sc.data() + sv, bg.data());
  gpu->backward(bg.data(), bg.data());
  engine::BasicAlignedBuffer<T> nx(sv);
  for (std::int64_t n = 0; n < np; ++n) nx[n] = T(double(x[n]) * double(g.nodes()));
  EXPECT_LE(rel_diff_real(g, bg.data(), nx.data()), tol) << name << " round trip";

  // convolve, in == out on the cuda side.
  engine::BasicAlignedBuffer<T> cc(sv), cg(sv);
  cpu->convolve(x.data(), cc.data(), m.data());
  std::copy(x.data(), x.data() + np, cg.data());
  gpu->convolve(cg.data(), cg.data(), m.data());
  const double d_cv = rel_diff_real(g, cg.data(), cc.data());
  EXPECT_LE(d_cv, tol) << name << " convolve";
  EXPECT_GT(gpu->seconds(), 0.0) << name;
  std::printf("gpu-vs-cpu convolution-%s-%dd-%lld rel diff %.3e\n", sizeof(T) == 8 ? "double" : "float", g.dim,
              (long long)g.cells[0], std::max({d_re, d_im, d_fw, d_bw, d_cv}));
}

const std::vector<Grid>& grids() {
  static const std::vector<Grid> g = {box_grid(1, {17, 1, 1}, 0, 1), box_grid(1, {16, 1, 1}, 0, 1),
                                      box_grid(2, {15, 8, 1}, 0, 1),  box_grid(2, {16, 9, 1}, 0, 1),
                                      box_grid(3, {9, 6, 5}, 0, 1),   box_grid(3, {10, 7, 4}, 0, 1)};
  return g;
}

}  // namespace

TEST(GpuConvolution, DoubleMatchesSerialFftw) {
  for (const Grid& g : grids()) convolution_matches_serial<double>(g, 1e-12);
}

TEST(GpuConvolution, FloatMatchesSerialFftw) {
  for (const Grid& g : grids()) convolution_matches_serial<float>(g, 1e-5);
}

// The operator's force and energy density (bond- and state-based, 2D and 3D, double and float) on random fields and a
// random mask: backend cuda against backend cpu.
namespace {

std::string op_deck(int dim, const std::string& model, const std::string& backend, const std::string& precision) {
  const std::string lo = dim == 2 ? "[0, 0]" : "[0, 0, 0]", hi = dim == 2 ? "[1, 1]" : "[1, 1, 1]";
  const std::string cells = dim == 2 ? "[20, 15]" : "[12, 9, 8]";
  return "problem: mechanics\nhorizon: " + std::string(dim == 2 ? "0.16" : "0.26") + "\nmaterial: {model: " + model +
         ", E: 2.0, rho: 1.0" + (model == "state_based" ? ", nu: 0.3" : "") + (dim == 2 ? ", plane: strain" : "") +
         "}\ndomain: {omega: {lo: " + lo + ", hi: " + hi + "}, periodic: true}\ndiscretization: {cells: " + cells +
         ", planner: estimate}\ntime: {t_final: 1}\nbackend: " + backend + "\nprecision: " + precision + "\n";
}

struct OperatorResult {
  std::vector<std::vector<double>> f;
  std::vector<double> W;
};

OperatorResult apply_operator(int dim, const std::string& model, const std::string& backend, const std::string& precision) {
  Deck d = Deck::from_string(op_deck(dim, model, backend, precision));
  mechanics::MechanicsSpec s = mechanics::read_spec(d.root());
  auto dec = engine::make_serial_decomposition(s.grid);
  mechanics::Operator op(s, *dec, 1);
  const Grid& g = s.grid;
  const std::int64_t np = g.padded_size();
  std::array<engine::AlignedBuffer, 3> u, f;
  for (int c = 0; c < 3; ++c) {
    u[std::size_t(c)] = engine::AlignedBuffer(np);
    f[std::size_t(c)] = engine::AlignedBuffer(np);
  }
  engine::AlignedBuffer lam(np), W(np);
  std::mt19937 rng(5u + unsigned(dim));
  std::uniform_real_distribution<double> U(-1, 1);
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        for (int c = 0; c < dim; ++c) u[std::size_t(c)][n] = U(rng);
        lam[n] = U(rng) > -0.6 ? 1.0 : 0.0;
      }
  op.set_mask(lam.data());
  op.force_and_energy({u[0].data(), u[1].data(), u[2].data()}, {f[0].data(), f[1].data(), f[2].data()}, W.data());
  OperatorResult r;
  auto real_nodes = [&](const double* a) {
    std::vector<double> v;
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) v.push_back(a[g.padded_index(i, j, l)]);
    return v;
  };
  for (int c = 0; c < dim; ++c) r.f.push_back(real_nodes(f[std::size_t(c)].data()));
  r.W = real_nodes(W.data());
  return r;
}

}  // namespace

TEST(GpuMechanics, OperatorMatchesCpu) {
  for (const std::string precision : {"double", "float"})
    for (int dim : {2, 3})
      for (const std::string model : {"bond_based", "state_based"}) {
        const double tol = precision == "double" ? 1e-12 : 1e-5;
        OperatorResult cpu = apply_operator(dim, model, "cpu", precision);
        OperatorResult gpu = apply_operator(dim, model, "cuda", precision);
        double d = rel_diff_values(std::int64_t(cpu.W.size()), gpu.W.data(), cpu.W.data());
        for (int c = 0; c < dim; ++c)
          d = std::max(d, rel_diff_values(std::int64_t(cpu.f[std::size_t(c)].size()), gpu.f[std::size_t(c)].data(),
                                          cpu.f[std::size_t(c)].data()));
        const std::string label = "mechanics-operator-" + model + "-" + std::to_string(dim) + "d-" + precision;
        std::printf("gpu-vs-cpu %s rel diff %.3e\n", label.c_str(), d);
        EXPECT_LE(d, tol) << label;
      }
}

// The glass-branching example at a tiny grid (a wider horizon and box so that it resolves), 20 Verlet steps, elastic
// and (G0 lowered) with bonds breaking: the summary's energies, broken nodes and the final fields, cpu vs cuda.
namespace {

struct MechanicsRun {
  nlohmann::json summary;
  io::Checkpoint fields;
};

MechanicsRun run_glass(std::vector<std::string> ov, const std::string& backend) {
  const std::string t_final = "1e-6";  // 20 steps of dt = 5e-8
  ov.insert(ov.begin(), {"discretization.cells=[51,21,4]", "horizon=5.1e-3", "domain.box.hi=[0.11,0.05,0.012]",
                         "time.t_final=" + t_final, "output.checkpoint_interval=" + t_final, "output.every=0",
                         "threads=1", "backend=" + backend});
  auto dir = fresh_dir("gpu-mechanics-" + backend);
  ov.push_back("output.dir=\"" + dir.string() + "\"");
  RunOptions opt;
  opt.quiet = true;
  MechanicsRun r;
  r.summary = run_deck(Deck::load(example("mechanics-glass-branching/deck.yaml"), ov), dir, opt);
  r.fields = io::read_checkpoint(dir / r.summary["checkpoint"].get<std::string>());
  std::filesystem::remove_all(dir);
  return r;
}

void glass_matches(const std::string& label, const std::vector<std::string>& ov, bool expect_fracture) {
  MechanicsRun cpu = run_glass(ov, "cpu");
  MechanicsRun gpu = run_glass(ov, "cuda");
  EXPECT_EQ(cpu.summary["backend"], "cpu");
  EXPECT_EQ(gpu.summary["backend"], "cuda");
  EXPECT_EQ(cpu.summary["steps"], gpu.summary["steps"]) << label;
  EXPECT_EQ(cpu.summary["broken_nodes"], gpu.summary["broken_nodes"]) << label;
  if (expect_fracture) {
    EXPECT_GT(cpu.summary["broken_nodes"].get<std::int64_t>(), 0) << label;
  }
  double d = 0;
  for (const auto& [name, a] : cpu.fields.arrays) {
    ASSERT_TRUE(gpu.fields.arrays.count(name)) << label << " " << name;
    const auto& b = gpu.fields.arrays.at(name);
    ASSERT_EQ(a.size(), b.size()) << label << " " << name;
    const double dn = rel_diff_values(std::int64_t(a.size()), b.data(), a.data());
    EXPECT_LE(dn, 1e-12) << label << " field " << name;
    d = std::max(d, dn);
  }
  const auto& ec = cpu.summary["energy"];
  const auto& eg = gpu.summary["energy"];
  double scale = 0;
  for (const char* k : {"kinetic", "elastic", "fracture", "external_work"}) scale = std::max(scale, std::abs(ec[k].get<double>()));
  for (const char* k : {"kinetic", "elastic", "fracture", "external_work"}) {
    const double de = std::abs(eg[k].get<double>() - ec[k].get<double>()) / std::max(scale, 1e-300);
    EXPECT_LE(de, 1e-12) << label << " energy." << k << ": cpu " << ec[k] << ", cuda " << eg[k];
    d = std::max(d, de);
  }
  std::printf("gpu-vs-cpu %s steps %lld rel diff %.3e\n", label.c_str(),
              (long long)cpu.summary["steps"].get<std::int64_t>(), d);
}

}  // namespace

TEST(GpuMechanics, GlassBranchingMatchesCpu) { glass_matches("mechanics-glass", {}, false); }

TEST(GpuMechanics, GlassBranchingFractureMatchesCpu) {
  glass_matches("mechanics-glass-fracture", {"material.G0=1e-2"}, true);
}
