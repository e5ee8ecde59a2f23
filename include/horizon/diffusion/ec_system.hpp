// The EC-constrained semi-discrete system on the Omega unknowns: x' = F(x, t) = chi (L E(x, t) + r(t)), its linear part and periodic preconditioner.
#pragma once
#include "horizon/diffusion/common.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "horizon/diffusion/system.hpp"
#include "horizon/engine/convolution.hpp"
#include "horizon/engine/fft.hpp"

namespace horizon::diffusion {

class BoxLift;

/// A vector of Omega values, one per entry of Domain::omega (same order), units of u.
using OmegaVector = std::vector<double>;

/// The embedded-constraint system with unknowns x = u on this process's Omega nodes. E(x, t) is the full padded
/// field: x on Omega, Gamma = c(t) + W x (the system's constraint pass), Lambda = 0. Then
///   F(x, t) = [L E(x, t) + r(t)] restricted to Omega   (units of u / time; L = nu L_gamma, the operator),
/// and, for a linear operator, F(x, t) = J x + F(0, t) with J x = [L E_0(x)]_Omega, E_0 the homogeneous
/// constraint map (W x on Gamma, no data). J does not depend on t (the weights W are fixed).
class EcSystem {
 public:
  explicit EcSystem(DiffusionSystem& sys);
  std::size_t size() const { return d_.omega.size(); }
  const Domain& domain() const { return d_; }
  int threads() const { return threads_; }
  /// Reductions over the ranks (norms of Omega vectors).
  const engine::Reduction& reduction() const { return sys_.reduction(); }
  DiffusionSystem& system() { return sys_; }

  /// x <- u on Omega.
  void gather(const double* u, double* x) const;
  /// u on Omega <- x, then Gamma from the constraints at time t, Lambda = 0 (u is padded, all nodes).
  void expand(const double* x, double t, double* u);
  /// f <- F(x, t) (one operator apply, one constraint pass). precise: double transforms also with `precision:
  /// float` (the evaluations an error estimate differences: float noise in F, about 1e-7 nu beta max|u|, would
  /// otherwise swamp h F-sized estimates at large steps).
  void rhs(const double* x, double t, double* f, bool precise = false);
  /// f <- F(U, t) for an already constrained padded field U (no constraint pass).
  void rhs_field(const double* U, double t, double* f, bool precise = false);
  /// y <- J x (linear operator only): one operator apply on the homogeneous extension.
  void jacobian(const double* x, double* y);
  /// y <- a x - b J x (the shifted operator of an implicit stage), the combination fused into the float path's
  /// gather pass; y must not alias x.
  void shifted_jacobian(double a, double b, const double* x, double* y);
  /// Fused access for steppers that combine stages over Omega in one pass: write the Omega values of the next
  /// evaluation point into field()[omega[q]] (Gamma and Lambda are owned by the system), then apply_field(t)
  /// applies the constraints at t and the operator; F on Omega is then applied()[omega[q]] + source()[omega[q]]
  /// (source() is null without a source). Same result and cost as rhs() without its gather/scatter passes.
  /// With the serial linear FFT operator applied() is field() (transformed in place): after apply_field the field
  /// holds L U, so every Omega value must be written again before the next apply_field.
  /// With single() the evaluations that are not precise use a float field instead: write into field_f(), read
  /// applied_f() (the constraints computed in double and stored rounded, the float transforms in place: no rounding
  /// and widening passes over the padded array); precise ones keep field() and applied().
  double* field() { return U_.data(); }
  void apply_field(double t, bool precise = false);
  const double* applied() const { return in_place_ ? U_.data() : LU_.data(); }
  bool single() const { return f32_; }
  float* field_f() { return Uf_.data(); }
  const float* applied_f() const { return Uf_.data(); }
  const double* source() const { return sys_.source() ? r_.data() : nullptr; }
  /// Increments of a float field (linear EC system): with increments(), F(x0 + d, t) = F(x0, t0) + L (E_0 d +
  /// D(t) - D(t0)) exactly, so a stage can transform the increment d instead of x0 + d (float round-off relative to
  /// |d|, not |x0|). True when nothing but the lift's D (time.lift: box) depends on t: Gamma data and the source
  /// constant in time (then they cancel in the difference).
  bool increments() const;
  /// The field_f() holding d on Omega <- L (E_0 d + D(t) - D(t0)) in place (one float apply); F(x0 + d, t) on Omega
  /// is then F(x0, t0) + applied_f()[omega[q]]. Needs single() and increments().
  void apply_increment(double t, double t0);
  /// f <- F(0, t) (boundary data and source only; double transforms, float ones with a lift: see set_lift). When
  /// neither the boundary data nor the source depend on t the first result is cached and later calls copy it (no
  /// operator apply).
  void forcing(double t, double* f);
  /// With a lift W (time.lift: box) the unknowns are x = v = u - W and the system is v' = F(v + W(t), t) - W'(t):
  /// expand (u itself, for outputs) adds W(t) to the Omega values, gather (u as it is) and jacobian are unchanged,
  /// rhs is F_v(x, t) = F(x + W(t), t) - W'(t) and forcing(t) is F_v(0, t). These never transform u itself: with
  /// E(u) = E_0(v) + E(W) (the maps are affine) and E(W) = W_B + D, W_B the box's own extension of W (nonzero on B
  /// and the box's Gamma, whose nearest-mirror images of W are exactly E's) and D nonzero on the cutouts' Gamma nodes
  /// only (D_g = c_g(t) + sum_q w_q W(layer of q) - W(layer of g)), F(u) = [L (E_0 v + D)]_Omega + L W_B and L W_B =
  /// W' on Omega (BoxLift's exactness). So the transform sees E_0 v + D, a field about |v| in size instead of |u|:
  /// the round-off of `precision: float` transforms, relative to the transformed field's norm, shrinks with it.
  /// apply_field follows the same contract: the caller writes v (not u) into field(), and applied() + source() is
  /// F_v; the per-node cost of W and W' is gone from the caller's passes (O(|D|) in apply_field instead).
  /// Builds the D terms from the constraint maps (O(|Gamma|) once); lift outlives the system's use of it.
  void set_lift(const BoxLift* lift);
  const BoxLift* lift() const { return lift_; }
  /// W(t) and W'(t) per layer of the lift's axis; the pointers of the last two times asked stay valid together.
  struct LiftTables {
    const double* w;
    const double* wdot;
  };
  LiftTables lift_tables(double t);
  /// x <- x - W(t) on Omega (u values to v values); a no-op without a lift.
  void unlift(double t, double* x);
  /// Number of operator applies so far.
  std::int64_t applies() const { return applies_; }
  /// max over ranks of x (for error ratios).
  double max_over_ranks(double x) const { return sys_.reduction().max(x); }
  /// sqrt(sum over ranks of sq / |Omega| over all ranks): the root mean square from local sums of squares.
  double rms_over_ranks(double sq) const {
    return std::sqrt(sys_.reduction().sum(sq) / double(std::max<std::int64_t>(sys_.omega_count(), 1)));
  }

 private:
  void constraints_at(double t);
  // Gamma and Lambda of U for the constraints at the last constraints_at(t): E(x), or with a lift E_0(x) + D(t).
  template <class T>
  void constrain_field(T* U, double t);
  // U += D on the cutouts' Gamma nodes for the lift table W: c_g + sum_q w_q W(layer of q) - W(layer of g), or with
  // W0 the difference D(W) - D(W0) (the offsets cancel).
  template <class T>
  void add_lift_terms(T* U, const double* W, const double* W0) const;
  // Uf_ (its Omega values written) <- E (lifted: E_0 + D(t); homogeneous: E_0) of them, transformed in place.
  void transform_float(double t, bool homogeneous);
  void update_source(double t);          // r_ <- r(t) on Omega when it is not current
  void add_source(double t, double* f);  // f += r(t) on Omega (no-op without a source)
  template <class T>
  void gather_from(const T* u, double* x) const;  // x <- u on Omega
  template <class T>
  void scatter_to(const double* x, T* u) const;   // u on Omega <- x
  template <class T>
  void gather_shifted(const T* lu, double a, double b, const double* x, double* y) const;  // y <- a x - b lu on Omega
  void op(const double* U, double* LU, double t, bool precise = false);
  double* lu() { return in_place_ ? U_.data() : LU_.data(); }
  DiffusionSystem& sys_;
  const Domain& d_;
  int threads_;
  AlignedBuffer U_, LU_, r_, g0_;
  bool f32_ = false;   // single(): float field for the evaluations that are not precise
  AlignedBufferF Uf_;
  // Serial linear FFT operator: it transforms U in place (L U overwrites U: no copy into a second array, no LU_);
  // every entry of U is rewritten before its next use (Omega by the caller, Gamma and Lambda by the constraints).
  bool in_place_ = false;
  std::vector<double> f0_;  // cached F(0) for time-independent data
  bool f0_ready_ = false;
  double t_set_ = -1e300, t_r_ = -1e300, t_g0_ = -1e300;
  bool g0_ready_ = false;
  std::int64_t applies_ = 0;
  struct Cached {  // W and W' on the lift's layers at time t
    double t = std::nan("");
    std::vector<double> w, wdot;
  };
  const BoxLift* lift_ = nullptr;
  std::array<Cached, 2> lift_cache_;
  int lift_next_ = 0;
  struct LiftGamma {  // the nodes of D: U[node[k]] += offsets()[slot[k]] + sum over [ptr[k], ptr[k+1]) of coef W[layer]
    std::vector<std::int64_t> node, slot, ptr;
    std::vector<std::uint32_t> layer;
    std::vector<double> coef;
  } lg_;
};

/// Omega vectors as padded fields, the input of the periodic preconditioners' transforms, and back. The extension
/// beyond Omega is the deck's solver.preconditioner: extended, Gamma = E_0 v (the constraints' homogeneous map, after
/// the halo exchange under MPI) and 0 elsewhere; periodic, 0 on every other node.
class OmegaField {
 public:
  explicit OmegaField(DiffusionSystem& sys);
  /// b (padded, local()) <- v on Omega, extended as above. Serial, where Omega, Gamma and Lambda cover every real
  /// node and the r2c reads no padding column, only Gamma and Lambda are zeroed first (a transform in place left
  /// other values there): 24 % of the nodes on the cube instead of a fill of the whole padded array.
  template <class T>
  void load(const double* v, T* b);
  /// z <- b on Omega.
  template <class T>
  void store(const T* b, double* z) const;

 private:
  DiffusionSystem& sys_;
  const Domain& d_;
  int threads_;
  bool covers_;
  bool extend_;  // solver.preconditioner: extended
};

/// nu (beta^N - mu_hat_k) >= 0 per mode of the system's symbol (minus the periodic operator's eigenvalues, 1/time).
std::vector<double> periodic_decay_rates(const DiffusionSystem& sys);

/// Inverse of the periodic operator shifted by a: P^{-1} v = IFFT[(a - b nu (mu_hat_k - beta^N))^{-1} FFT(E v)]
/// restricted back to Omega, E v the extension of v: by the constraints' homogeneous map E_0 (solver.preconditioner:
/// extended, the default: Gamma holds the mirror images of v that the operator J sees, Lambda = 0) or by 0 (periodic).
/// The extension keeps the Neumann faces' images in the transform: GMRES iterations, 128^3 cube cutout, adaptive
/// BDF2 with the lift 69 -> 49; 64^3 backward Euler 326 -> 260, steady solves 30 -> 21 (2D plate with holes).
/// With a = 1, b = theta dt it is the inverse of (I - theta dt L_periodic), the preconditioner of the implicit
/// steps; with a = 0, b = 1 it is the inverse of -L_periodic (steady solve), its k = 0 mode (symbol 0) replaced by
/// the smallest nonzero |nu (beta^N - mu_hat_k)|. Cost: one r2c and one c2r of the periodic grid (the system's
/// convolution; with `precision: float` float transforms on a float buffer, serial), and with the extension one
/// constraint pass (after the halo exchange, MPI).
class PeriodicPreconditioner {
 public:
  explicit PeriodicPreconditioner(DiffusionSystem& sys);
  void set_shift(double a, double b);
  void apply(const double* v, double* z);

 private:
  template <class T>
  void apply_on(T* b, engine::BasicConvolution<T>& conv, const T* mult, const double* v, double* z);
  DiffusionSystem& sys_;
  int threads_;
  double nu_, beta_;
  OmegaField field_;
  std::vector<double> mult_, dk_;
  double dmin_ = 0;
  AlignedBuffer buf_;
  std::unique_ptr<Convolution> conv_;
  // precision: float: the same transforms in fftwf on a float buffer (a preconditioner needs no more).
  std::unique_ptr<engine::BasicConvolution<float>> conv_f_;
  AlignedBufferF buf_f_;
  std::vector<float> mult_f_;
};

}  // namespace horizon::diffusion
