// Test helper: small 1D/2D/3D diffusion set-ups run by the CPU steppers and by a DeviceStepper (host or cuda engine).
#pragma once
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/device_stepper.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/stepper.hpp"

namespace horizon::testing {

using namespace horizon::diffusion;

struct DeviceCase {
  std::string name;
  Grid g;
  DomainSpec ds;
  BoundarySpec bs;
  KernelType kt = KernelType::conic;
  double kc = 1, nu = 1, delta = 0.2;
  std::optional<NonlinearSpec> nl;
  std::optional<std::string> source;
  std::string initial = "0";
  StepperConfig cfg;
  int steps = 20;
  Kernel kernel() const { return Kernel(kt, delta, kc); }
};

inline Expression node_expr(const std::string& s) { return Expression(s, node_variables()); }

inline Face face(int axis, double pos, int sign, BcType t, const std::string& v) {
  Face f;
  f.axis = axis;
  f.position = pos;
  f.sign = sign;
  f.type = t;
  f.value = node_expr(v);
  return f;
}

inline Grid box_grid(int dim, std::array<std::int64_t, 3> cells, double lo, double hi) {
  Grid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) {
    g.cells[a] = cells[a];
    g.lo[a] = lo;
    g.spacing[a] = (hi - lo) / double(cells[a]);
  }
  return g;
}

/// dt at `fraction` of the stability limit of the configuration.
inline void set_dt(DeviceCase& c, double fraction, double nonlinear_factor = 1) {
  c.cfg.dt = fraction * stability_constant(c.cfg.integrator) /
             stiffness_rate(c.g, c.kernel(), c.nu, nonlinear_factor, c.cfg.method, c.cfg.penalty);
}

/// 1D, Section 5.1-like: conic kernel, Dirichlet faces with time-dependent data, a time-dependent source.
inline DeviceCase case_1d(Integrator integ, ConstraintMethod m) {
  DeviceCase c;
  c.name = "1d";
  c.g = box_grid(1, {96, 1, 1}, -1.2, 1.2);
  c.ds.omega_lo = {-1, 0, 0};
  c.ds.omega_hi = {1, 0, 0};
  c.delta = 0.2;
  c.nu = 0.2;
  c.kc = 12 / (0.2 * 0.2 * 0.2);
  c.bs.outer = {face(0, -1, -1, BcType::dirichlet, "-1 + 0.1*t"), face(0, 1, +1, BcType::neumann, "1")};
  c.source = "exp(-nu*t)*sin(pi*x)";
  c.initial = "x + sin(pi*x)";
  c.cfg.integrator = integ;
  c.cfg.method = m;
  if (m == ConstraintMethod::vp) c.cfg.penalty = 0.05;
  set_dt(c, 0.8);
  return c;
}

/// 2D, Section 5.2-like: nonlinear eq. 61 (f = h = u) or eq. 34 (f = 1 + ..., h = u: different texts),
/// volume constraint on the complement, manufactured-solution source.
inline DeviceCase case_2d(bool same, Integrator integ) {
  DeviceCase c;
  c.name = same ? "2d-nonlinear-same" : "2d-nonlinear-fh";
  c.g = box_grid(2, {40, 36, 1}, -1.4, 1.4);
  c.ds.omega_lo = {-1, -1, 0};
  c.ds.omega_hi = {1, 1, 0};
  c.ds.gamma_complement = true;
  c.delta = 0.4;
  c.nu = 1;
  c.kc = 0.2;
  c.bs.volume = node_expr("exp(-0.2*t)*(1-x^2)*(1-y^2)");
  c.nl = NonlinearSpec{node_expr(same ? "u" : "2"), node_expr("u")};
  c.source = "-0.2*exp(-0.2*t)*(1-x^2)*(1-y^2)";
  c.initial = "(1-x^2)*(1-y^2)";
  c.cfg.integrator = integ;
  set_dt(c, 0.8, same ? 1.0 : 2.0);
  return c;
}

/// 3D, Section 5.3-like: inverse-square kernel, a box cutout with Neumann faces, Dirichlet top/bottom, nearest mirror.
inline DeviceCase case_3d(Integrator integ, std::int64_t n = 24) {
  DeviceCase c;
  c.name = "3d-cutout";
  c.g = box_grid(3, {n, n + 1, n - 1}, -1.1, 1.1);
  c.ds.omega_lo = {-1, -1, -1};
  c.ds.omega_hi = {1, 1, 1};
  Shape s;
  s.type = Shape::Type::box;
  s.lo = {-0.5, -0.5, -0.1};
  s.hi = {0.5, 0.5, 0.1};
  c.ds.cutouts = {s};
  c.delta = 0.1;
  c.nu = 10;
  c.kt = KernelType::inverse_square;
  c.bs.mirror = Mirror::nearest;
  c.bs.outer = {face(0, -1, -1, BcType::neumann, "0"), face(0, 1, 1, BcType::neumann, "0"),
                face(1, -1, -1, BcType::neumann, "0"), face(1, 1, 1, BcType::neumann, "0"),
                face(2, -1, -1, BcType::dirichlet, "0"), face(2, 1, 1, BcType::dirichlet, "1")};
  std::vector<Face> cf;
  for (int a = 0; a < 3; ++a) {
    cf.push_back(face(a, s.lo[a], +1, BcType::neumann, "0"));
    cf.push_back(face(a, s.hi[a], -1, BcType::neumann, "0"));
  }
  c.bs.cutout_faces = {cf};
  c.initial = "0.5*(z+1)";
  c.cfg.integrator = integ;
  set_dt(c, 0.8);
  return c;
}

/// The real-node values after c.steps steps, by the CPU steppers (engine empty) or a DeviceStepper with that engine.
inline std::vector<double> run_case(const DeviceCase& c, const std::string& engine = "") {
  const Grid& g = c.g;
  Kernel k = c.kernel();
  Domain d = build_domain(g, c.ds, c.delta, 1);
  Constraints cons(g, c.ds, d, c.bs, c.delta, c.nu, 1);
  std::optional<NodeFunction> src;
  if (c.source) src.emplace(node_expr(*c.source), g, c.delta, c.nu, 1);
  std::unique_ptr<Operator> op;
  std::unique_ptr<Stepper> st;
  DeviceStepper* dev = nullptr;
  if (!engine.empty()) {
    auto ds = make_device_stepper(engine, g, k, c.nu, d, cons, src ? &*src : nullptr, c.nl, c.cfg);
    dev = ds.get();
    st = std::move(ds);
  } else if (!c.nl && c.cfg.method == ConstraintMethod::ec && c.cfg.integrator == Integrator::euler) {
    st = make_fused_euler_ec(g, k, c.nu, d, cons, src ? &*src : nullptr, c.cfg.dt, 1, Planner::estimate);
  } else {
    op = make_fft_operator(g, k, c.nu, c.nl, 1, Planner::estimate);
    st = make_stepper(g, *op, d, cons, src ? &*src : nullptr, c.cfg);
  }
  AlignedBuffer u(g.padded_size());
  std::vector<double> tmp(std::size_t(g.padded_size()), 0.0);
  NodeFunction(node_expr(c.initial), g, c.delta, c.nu, 1).evaluate(nullptr, 0.0, tmp.data());
  for (std::int64_t n : d.omega) u[n] = tmp[std::size_t(n)];
  st->initialize(u.data(), 0.0);
  for (int n = 0; n < c.steps; ++n) st->step(u.data(), n);
  if (dev) dev->download(u.data());
  std::vector<double> out;
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) out.push_back(u[g.padded_index(i, j, l)]);
  return out;
}

/// max |a - b| / max |a|.
inline double relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0, m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d = std::max(d, std::abs(a[i] - b[i]));
    m = std::max(m, std::abs(a[i]));
  }
  return a.size() != b.size() ? INFINITY : d / (m > 0 ? m : 1);
}

}  // namespace horizon::testing
