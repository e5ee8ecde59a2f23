// The linearised peridynamic force density (bond-based and LPS state-based) as FFT convolutions with a node mask lambda.
#pragma once
#include <array>
#include <functional>
#include <cstdint>
#include <memory>
#include <vector>

#include "horizon/core/grid.hpp"
#include "horizon/engine/convolution.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/mechanics/spec.hpp"

namespace horizon::mechanics {

/// Up to three components of a vector field, each a padded array of the decomposition's local grid.
using Fields = std::array<double*, 3>;
using ConstFields = std::array<const double*, 3>;
/// A pass that rides on the force's last pointwise pass: called once for every owned row of the box with [begin, end),
/// the row's real nodes as local padded indices (the decomposition's offset included), after f (and W) are final on
/// that row, on the OpenMP thread `thread` (0 <= thread < Operator::threads()) that wrote them, while the row is still
/// in its cache; rows come in no fixed order and concurrently.
using RowHook = std::function<void(int thread, std::int64_t begin, std::int64_t end)>;

/// The kernels of the operator on the periodic lattice (units: c in N/m^(d+2); xi in m; dV = cell volume):
///   omega(xi) = w(|xi|) / |xi| for 0 < |xi| <= delta (w = 1, or 1/2 on the horizon sphere with the trapezoid rule),
///   C_ij(xi)  = c omega xi_i xi_j / |xi|^2   (bond-based: the micromodulus tensor c xi_i xi_j / |xi|^3),
///   A_i(xi)   = omega xi_i                   (state-based dilatation),
/// and, with the correlation (K * F)(x) = sum_xi K(xi) F(x + xi) dV and eta = u(x + xi) - u(x):
///   B_ij = C_ij * lambda,  a_i = A_i * lambda,  G_i = sum_j C_ij * (lambda u_j),
///   theta = (d / m) lambda [sum_j A_j * (lambda u_j) - sum_j a_j u_j]                    (state-based),
///   f_i   = lambda [G_i - sum_j B_ij u_j] + alpha lambda [theta a_i + A_i * (lambda theta)],
/// the force density (N/m^3 in 3D; per unit thickness in 2D) of the bonds between nodes with lambda = 1. f derives from the
/// stored energy E = sum_x dV W(x) with
///   W = lambda/4 [sum_ij C_ij * (lambda u_i u_j) - 2 u.G + sum_ij B_ij u_i u_j] + alpha m / (2 d) theta^2.
/// Even kernels have real DFTs (one multiplier each), odd ones imaginary DFTs. FFT pairs per force evaluation:
/// d (bond-based: d forward transforms of lambda u_j, d backward of G_i) or d + 1 (state-based: plus theta's
/// backward and lambda theta's forward). A new mask costs 1 forward and d(d+1)/2 (+ d) backward transforms; W adds
/// d(d+1)/2 forward transforms and 1 backward.
/// Precision: `spec.precision` f32 runs the FFT path in float (fftwf; the spectra, C_ij * lambda, A_i * lambda and theta
/// as float, the symbols computed in double and rounded once, the spectral combination in float (its inputs and
/// result are float spectra), every pointwise pass accumulating in double), serial or cuda decomposition only; u, f, W and lambda stay double. Memory per node then drops by 4 bytes per operator array.
class Operator {
 public:
  Operator(const MechanicsSpec& spec, const engine::Decomposition& decomposition, int threads);
  ~Operator();

  int dim() const { return dim_; }
  int threads() const { return threads_; }
  engine::Precision precision() const { return precision_; }
  /// Sets the node mask lambda (a local padded array, 1 bonded / 0 void or broken) and computes B_ij and a_i.
  void set_mask(const double* lambda);
  const double* mask() const;
  /// f = F(u) on the owned nodes (f's other entries untouched); u and f are local padded arrays (with the offset of
  /// the decomposition applied inside).
  /// `hook` (optional): see RowHook. f and W are 0 on the rows without a bonded node: written there on the first
  /// call after set_mask() or with other arrays, and left as they are on later calls (nothing else writes there).
  void force(const ConstFields& u, const Fields& f, const RowHook* hook = nullptr);
  /// W (energy per volume, J/m^3 in 3D) on the owned nodes for the current mask, and f as force() (shares transforms).
  void force_and_energy(const ConstFields& u, const Fields& f, double* W, const RowHook* hook = nullptr);
  /// The preconditioner z = K^-1 r of the periodic lattice: K(k) = B(0) - C_hat(k) + alpha (d/m) s s^T dV^2, regularised
  /// by kappa0 I (kappa0: K's smallest nonzero diagonal), per wavenumber; r and z local padded (owned nodes).
  void precondition(const ConstFields& r, const Fields& z);
  /// sqrt(max_k lambda_max(K(k)) / rho): the highest angular frequency of the periodic lattice (1/s).
  double max_frequency(double rho);
  /// The preconditioner's regularisation: the smallest diagonal entry of K(k) over k != 0 (N/m^(d+2)).
  double kappa0() const;
  /// Forward + backward transform pairs executed so far.
  double fft_pairs() const;
  std::int64_t forward_count() const;
  /// Seconds spent in the transforms (forward + backward, copies of the MPI backend included).
  double fft_seconds() const;
  std::int64_t backward_count() const;
  /// (omega0 * lambda) with omega0 the horizon indicator: bonds of each node to nodes with lambda = 1 (per dV).
  void bond_count(const double* lambda, double* out);
  /// The symbol of C_ij (multiplier order) for tests: dV Re DFT(C_ij), in double.
  const std::vector<double>& symbol(int i, int j) const;
  double beta() const;

  class Impl;

 private:
  int dim_, threads_;
  engine::Precision precision_;
  std::unique_ptr<Impl> impl_;
};

/// The same force density by the direct double sum over the horizon (serial, O(N m^d)), for verification:
/// f_i(x) = lambda(x) sum_xi lambda(x + xi) [C_ij(xi) eta_j + alpha A_i(xi) (theta(x) + theta(x + xi))] dV.
void direct_force(const MechanicsSpec& spec, const Grid& g, const double* lambda, const ConstFields& u, const Fields& f);

}  // namespace horizon::mechanics
