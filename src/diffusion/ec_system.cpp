// The EC-constrained system on the Omega unknowns (right-hand side, linear part, forcing) and the periodic FFT preconditioner.
#include "horizon/diffusion/ec_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "horizon/diffusion/box_lift.hpp"

namespace horizon::diffusion {

EcSystem::EcSystem(DiffusionSystem& sys) : sys_(sys), d_(sys.domain()), threads_(sys.threads()) {
  const std::int64_t n = sys.local().padded_size();
  U_ = AlignedBuffer(n);
  in_place_ = sys.serial_linear_fft();
  if (!in_place_) LU_ = AlignedBuffer(n);
  r_ = AlignedBuffer(n);
  g0_ = AlignedBuffer(n);
  f32_ = sys.float_transforms();
  if (f32_) Uf_ = AlignedBufferF(n);
}

template <class T>
void EcSystem::gather_from(const T* u, double* x) const {
  const std::int64_t n = std::int64_t(d_.omega.size());
  const std::int64_t* om = d_.omega.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) x[q] = double(u[om[q]]);
}

template <class T>
void EcSystem::scatter_to(const double* x, T* u) const {
  const std::int64_t n = std::int64_t(d_.omega.size());
  const std::int64_t* om = d_.omega.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) u[om[q]] = T(x[q]);
}

void EcSystem::gather(const double* u, double* x) const { gather_from(u, x); }

void EcSystem::constraints_at(double t) {
  if (t != t_set_) {
    sys_.constraints().set_time(t);
    t_set_ = t;
  }
}

void EcSystem::op(const double* U, double* LU, double t, bool precise) {
  if (precise) sys_.apply_double(U, LU, t);
  else sys_.apply(U, LU, t);
  ++applies_;
}

void EcSystem::expand(const double* x, double t, double* u) {
  const std::int64_t n = std::int64_t(d_.omega.size());
  const std::int64_t* om = d_.omega.data();
  if (lift_) {
    const double* W = lift_tables(t).w;
    const std::uint32_t* layer = lift_->layer_of_omega().data();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t q = 0; q < n; ++q) u[om[q]] = x[q] + W[layer[q]];
  } else {
    scatter_to(x, u);
  }
  constraints_at(t);
  sys_.constrain(u);
}

EcSystem::LiftTables EcSystem::lift_tables(double t) {
  // Two slots, the least recently used one refilled: the tables of the last two times asked stay valid together
  // (a stage reads W'(t_prev) and writes W(t_next) in one pass).
  for (int i = 0; i < 2; ++i)
    if (Cached& c = lift_cache_[std::size_t(i)]; c.t == t) {
      lift_next_ = 1 - i;
      return {c.w.data(), c.wdot.data()};
    }
  Cached& c = lift_cache_[std::size_t(lift_next_)];
  lift_next_ ^= 1;
  c.t = t;
  c.w.resize(std::size_t(lift_->nodes()));
  c.wdot.resize(std::size_t(lift_->nodes()));
  lift_->tables(t, c.w.data(), c.wdot.data());
  return {c.w.data(), c.wdot.data()};
}

void EcSystem::unlift(double t, double* x) {
  if (!lift_) return;
  const double* W = lift_tables(t).w;
  const std::uint32_t* layer = lift_->layer_of_omega().data();
  const std::int64_t n = std::int64_t(d_.omega.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) x[q] -= W[layer[q]];
}

void EcSystem::set_lift(const BoxLift* lift) {
  lift_ = lift;
  lg_ = LiftGamma{};
  if (!lift) return;
  const engine::Constraints& c = sys_.constraints();
  const engine::StencilMaps::Flat f = c.flat_maps();
  const std::vector<std::int64_t>& gm = c.gamma_nodes();
  lg_.ptr.push_back(0);
  for (std::size_t k = 0; k < gm.size(); ++k) {
    // Beyond B only across faces of the other axes (zero-flux), W_B is W of the node's own layer on the axis; a
    // node beyond B along the axis is a Gamma node of the box itself: E(W) = W_B there, D = 0.
    const bool inside = lift->box_layer(gm[k]) >= 0;
    const std::int64_t own = lift->axis_layer(gm[k]);
    if (own < 0) continue;
    std::map<std::int64_t, double> terms;  // D_g = c_g + sum_q w_q W(layer of q) - W(own layer), by layer
    terms[own] -= 1.0;
    for (std::int64_t q = f.ptr[k]; q < f.ptr[k + 1]; ++q) {
      const std::int64_t r = lift->box_layer(f.idx[std::size_t(q)]);
      if (r < 0) throw std::logic_error("EcSystem::set_lift: a cutout's Gamma node reads a node outside the box");
      terms[r] += f.w[std::size_t(q)];
    }
    // Outside B the box's own mirror gives D = 0 (its one term is the own layer; a node across a symmetry plane
    // inside a cutout crossing it reads the cutout's mirror layer instead and keeps its D).
    if (!inside && std::all_of(terms.begin(), terms.end(), [](const auto& e) { return e.second == 0.0; })) continue;
    lg_.node.push_back(gm[k]);
    lg_.slot.push_back(std::int64_t(k));
    for (const auto& [r, w] : terms)
      if (w != 0.0) {
        lg_.layer.push_back(std::uint32_t(r));
        lg_.coef.push_back(w);
      }
    lg_.ptr.push_back(std::int64_t(lg_.layer.size()));
  }
}

template <class T>
void EcSystem::constrain_field(T* U, double t) {
  if (!lift_) {
    sys_.constrain(U);
    return;
  }
  sys_.constraints().apply_homogeneous(U);  // E_0: Gamma from the Omega values, no data; Lambda = 0
  add_lift_terms(U, lift_tables(t).w, nullptr);
}

template <class T>
void EcSystem::add_lift_terms(T* U, const double* W, const double* W0) const {
  const double* c = sys_.constraints().offsets().data();
  const std::int64_t n = std::int64_t(lg_.node.size());
  const std::int64_t *node = lg_.node.data(), *slot = lg_.slot.data(), *ptr = lg_.ptr.data();
  const std::uint32_t* layer = lg_.layer.data();
  const double* coef = lg_.coef.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < n; ++k) {
    double d = W0 ? 0.0 : c[slot[k]];
    if (W0)
      for (std::int64_t q = ptr[k]; q < ptr[k + 1]; ++q) d += coef[q] * (W[layer[q]] - W0[layer[q]]);
    else
      for (std::int64_t q = ptr[k]; q < ptr[k + 1]; ++q) d += coef[q] * W[layer[q]];
    U[node[k]] = T(double(U[node[k]]) + d);
  }
}

bool EcSystem::increments() const {
  const NodeFunction* src = sys_.source();
  return !sys_.constraints().depends_on_time() && (!src || !src->depends_on_time());
}

void EcSystem::apply_increment(double t, double t0) {
  float* U = Uf_.data();
  sys_.constraints().apply_homogeneous(U);  // E_0 d (the constant data cancel in the difference)
  if (lift_ && t != t0) {  // D(t) - D(t0) on the cutouts' Gamma nodes
    const double* W0 = lift_tables(t0).w;
    add_lift_terms(U, lift_tables(t).w, W0);  // the other table slot: W0 stays valid
  }
  sys_.apply(U, t);
  ++applies_;
}

void EcSystem::transform_float(double t, bool homogeneous) {
  float* U = Uf_.data();
  if (homogeneous) {
    sys_.constraints().apply_homogeneous(U);
  } else {
    constraints_at(t);
    constrain_field(U, t);
  }
  sys_.apply(U, t);
  ++applies_;
}

void EcSystem::apply_field(double t, bool precise) {
  if (f32_ && !precise) {
    transform_float(t, false);
  } else {
    constraints_at(t);
    constrain_field(U_.data(), t);
    op(U_.data(), lu(), t, precise);
  }
  update_source(t);
}

void EcSystem::update_source(double t) {
  const NodeFunction* src = sys_.source();
  if (src && (src->depends_on_time() ? t != t_r_ : t_r_ == -1e300)) {
    src->evaluate_at(d_.omega, nullptr, t, r_.data());
    t_r_ = t;
  }
}

void EcSystem::rhs_field(const double* U, double t, double* f, bool precise) {
  op(U, lu(), t, precise);
  gather(lu(), f);
  add_source(t, f);
}

void EcSystem::add_source(double t, double* f) {
  if (sys_.source()) {
    update_source(t);
    const std::int64_t n = std::int64_t(d_.omega.size());
    const std::int64_t* om = d_.omega.data();
    const double* r = r_.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t q = 0; q < n; ++q) f[q] += r[om[q]];
  }
}

void EcSystem::rhs(const double* x, double t, double* f, bool precise) {
  // F(x, t), or with a lift F_v(x, t) = [L (E_0 x + D(t))]_Omega (+ r): see set_lift.
  if (f32_ && !precise) {
    scatter_to(x, Uf_.data());
    transform_float(t, false);
    gather_from(Uf_.data(), f);
    add_source(t, f);
    return;
  }
  scatter_to(x, U_.data());
  constraints_at(t);
  constrain_field(U_.data(), t);
  rhs_field(U_.data(), t, f, precise);
}

void EcSystem::forcing(double t, double* f) {
  const NodeFunction* src = sys_.source();
  if (lift_) {  // F_v(0, t) = F(W(t), t) - W'(t) = [L D(t)]_Omega (+ r): one apply per call (D depends on t)
    std::fill(f, f + d_.omega.size(), 0.0);
    rhs(f, t, f, false);  // D is about |v| in size, so float transforms do here too; x = f is read before f is written
    return;
  }
  const bool constant = !sys_.constraints().depends_on_time() && (!src || !src->depends_on_time());
  if (constant && f0_ready_) {
    std::copy(f0_.begin(), f0_.end(), f);
    return;
  }
  std::fill(U_.data(), U_.data() + sys_.local().padded_size(), 0.0);
  constraints_at(t);
  sys_.constrain(U_.data());
  rhs_field(U_.data(), t, f, true);
  if (constant) {
    f0_.assign(f, f + d_.omega.size());
    f0_ready_ = true;
  }
}

template <class T>
void EcSystem::gather_shifted(const T* lu, double a, double b, const double* x, double* y) const {
  const std::int64_t n = std::int64_t(d_.omega.size());
  const std::int64_t* om = d_.omega.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) y[q] = a * x[q] - b * double(lu[om[q]]);
}

void EcSystem::shifted_jacobian(double a, double b, const double* x, double* y) {
  if (f32_) {
    scatter_to(x, Uf_.data());
    transform_float(t_set_, true);
    gather_shifted(Uf_.data(), a, b, x, y);
    return;
  }
  jacobian(x, y);
  const std::int64_t n = std::int64_t(d_.omega.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) y[q] = a * x[q] - b * y[q];
}

void EcSystem::jacobian(const double* x, double* y) {
  if (f32_) {  // float field: E_0 directly (the linear part of the maps)
    scatter_to(x, Uf_.data());
    transform_float(t_set_, true);
    gather_from(Uf_.data(), y);
    return;
  }
  // Homogeneous extension: E(x, t_set) - E(0, t_set) on Gamma (the data c(t) cancels exactly in exact arithmetic).
  if (!g0_ready_ || t_g0_ != t_set_) {
    if (t_set_ == -1e300) constraints_at(0.0);
    std::fill(g0_.data(), g0_.data() + sys_.local().padded_size(), 0.0);
    sys_.constrain(g0_.data());
    t_g0_ = t_set_;
    g0_ready_ = true;
  }
  double* U = U_.data();
  scatter_to(x, U);
  sys_.constrain(U);
  const std::int64_t ng = std::int64_t(d_.gamma.size());
  const std::int64_t* gm = d_.gamma.data();
  const double* g0 = g0_.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < ng; ++q) U[gm[q]] -= g0[gm[q]];
  op(U, lu(), t_set_);
  gather(lu(), y);
}

OmegaField::OmegaField(DiffusionSystem& sys)
    : sys_(sys), d_(sys.domain()), threads_(sys.threads()),
      covers_(sys.decomposition().name() == "serial" &&
              std::int64_t(d_.omega.size() + d_.gamma.size() + d_.gap.size()) >= sys.local().nodes()),
      extend_(sys.spec().time.pc_extended) {}

template <class T>
void OmegaField::load(const double* v, T* b) {
  if (covers_) {
    for (const std::vector<std::int64_t>* list : {&d_.gamma, &d_.gap}) {
      const std::int64_t n = std::int64_t(list->size());
      const std::int64_t* idx = list->data();
#pragma omp parallel for num_threads(threads_) schedule(static)
      for (std::int64_t q = 0; q < n; ++q) b[idx[q]] = T(0);
    }
  } else {
    std::fill(b, b + sys_.local().padded_size(), T(0));
  }
  const std::int64_t n = std::int64_t(d_.omega.size());
  const std::int64_t* om = d_.omega.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) b[om[q]] = T(v[q]);
  if (extend_) sys_.constrain_homogeneous(b);
}

template <class T>
void OmegaField::store(const T* b, double* z) const {
  const std::int64_t n = std::int64_t(d_.omega.size());
  const std::int64_t* om = d_.omega.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) z[q] = double(b[om[q]]);
}

template void OmegaField::load<double>(const double*, double*);
template void OmegaField::load<float>(const double*, float*);
template void OmegaField::store<double>(const double*, double*) const;
template void OmegaField::store<float>(const float*, double*) const;

std::vector<double> periodic_decay_rates(const DiffusionSystem& sys) {
  std::vector<double> d = sys.symbol();
  for (double& x : d) x = sys.nu() * (sys.beta() - x);
  return d;
}

PeriodicPreconditioner::PeriodicPreconditioner(DiffusionSystem& sys)
    : sys_(sys), threads_(sys.threads()), nu_(sys.nu()), field_(sys) {
  if (sys.float_transforms()) {
    conv_f_ = make_serial_convolution<float>(sys.global(), threads_, sys.spec().planner, true);  // plans first
    buf_f_ = AlignedBufferF(sys.local().padded_size());
  } else {
    conv_ = sys.convolution(true);  // plans first; they run in place on buf_
    buf_ = AlignedBuffer(sys.local().padded_size());
  }
  beta_ = sys.beta();
  dk_ = periodic_decay_rates(sys);
  // The smallest nonzero decay rate (over the ranks): it stands in for the k = 0 mode of the steady operator.
  dmin_ = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < dk_.size(); ++k)
    if (dk_[k] > 1e-12 * nu_ * beta_ && (k > 0 || sys_.owned().first[sys_.global().dim - 1] != 0 ||
                                         sys_.decomposition().name() != "serial"))
      dmin_ = std::min(dmin_, dk_[k]);
  dmin_ = sys_.reduction().max(-dmin_) * -1.0;
  if (!std::isfinite(dmin_)) dmin_ = nu_ * beta_;  // regularises the k = 0 mode of the pure operator
  mult_.assign(dk_.size(), 1.0);
  set_shift(1.0, 0.0);
}

void PeriodicPreconditioner::set_shift(double a, double b) {
  const double inv_n = 1.0 / double(sys_.global().nodes());
  const std::size_t ns = dk_.size();
  if (a == 0.0) {
    for (std::size_t k = 0; k < ns; ++k) {
      const double dk = (dk_[k] < dmin_) ? dmin_ : dk_[k];
      mult_[k] = inv_n / (a + b * dk);
    }
  } else {
    const double* d = dk_.data();
    double* m = mult_.data();
#pragma omp parallel for simd num_threads(threads_) schedule(static)
    for (std::size_t k = 0; k < ns; ++k) m[k] = inv_n / (a + b * d[k]);
  }
  if (conv_f_) mult_f_.assign(mult_.begin(), mult_.end());
}

template <class T>
void PeriodicPreconditioner::apply_on(T* b, engine::BasicConvolution<T>& conv, const T* mult, const double* v,
                                      double* z) {
  field_.load(v, b);
  const std::int64_t off = sys_.offset();
  conv.convolve(b + off, b + off, mult);
  field_.store(b, z);
}

void PeriodicPreconditioner::apply(const double* v, double* z) {
  if (conv_f_) apply_on(buf_f_.data(), *conv_f_, mult_f_.data(), v, z);
  else apply_on(buf_.data(), *conv_, mult_.data(), v, z);
}

}  // namespace horizon::diffusion
