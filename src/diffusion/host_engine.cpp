// The reference device engine in plain C++ (FFTW): the same kernels as src/cuda/cuda_engine.cu, one loop each.
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "horizon/diffusion/device_engine.hpp"
#include "horizon/diffusion/fft.hpp"

namespace horizon::diffusion {

std::size_t DevicePlan::field_bytes() const {
  std::size_t fields = 2 + 1;  // u, work, chi
  if (generic_buffers) fields += 1 + (rk4 ? 2 : 0) + (vp ? 1 : 0);
  if (source) fields += 1;
  if (nonlinear) fields += same ? 4 : 7;  // fa, (ha,) t1, c1, c2 (, c3, c4)
  std::size_t bytes = fields * std::size_t(padded_size) * sizeof(double);
  bytes += symbol.size() * sizeof(double);
  bytes += (omega.size() + gamma.size() + gap.size() + ptr.size() + idx.size()) * sizeof(std::int64_t);
  bytes += (w.size() + gamma.size()) * sizeof(double);
  return bytes;
}

namespace {

class HostEngine final : public DeviceEngine {
 public:
  explicit HostEngine(const DevicePlan& p) : p_(p) {
    g_.dim = p.dim;
    g_.cells = p.cells;
    for (Slot s : {Slot::u, Slot::work}) buf(s);
    fft_ = std::make_unique<FftPair>(g_, buf(Slot::work), 1, Planner::estimate);
    c_.assign(p.gamma.size(), 0.0);
    if (p.nonlinear) {
      for (int i = 0; i < (p.same ? 4 : 7); ++i) extra_.emplace_back(std::size_t(p.padded_size), 0.0);
    }
  }

  void upload(Slot s, const double* h) override { std::copy(h, h + p_.padded_size, buf(s)); }
  void download(Slot s, double* h) override { std::copy(buf(s), buf(s) + p_.padded_size, h); }
  void copy(Slot d, Slot s) override { std::copy(buf(s), buf(s) + p_.padded_size, buf(d)); }
  void set_offsets(const double* c) override { std::copy(c, c + p_.gamma.size(), c_.begin()); }
  void set_omega(Slot s, const double* packed, double scale) override {
    double* a = buf(s);
    for (std::size_t q = 0; q < p_.omega.size(); ++q) a[p_.omega[q]] = scale * packed[q];
  }

  void constrain(Slot s, bool also_work) override {
    double* u = buf(s);
    double* also = also_work ? buf(Slot::work) : nullptr;
    for (std::size_t k = 0; k < p_.gamma.size(); ++k) {
      double v = c_[k];
      for (std::int64_t q = p_.ptr[k]; q < p_.ptr[k + 1]; ++q) v += p_.w[std::size_t(q)] * u[p_.idx[std::size_t(q)]];
      u[p_.gamma[k]] = v;
      if (also) also[p_.gamma[k]] = v;
    }
    for (std::int64_t n : p_.gap) {
      u[n] = 0.0;
      if (also) also[n] = 0.0;
    }
  }

  void apply_operator(Slot in_slot, Slot out_slot) override {
    const double* u = buf(in_slot);
    double* Lu = buf(out_slot);
    if (!p_.nonlinear) {
      convolve(u, Lu, p_.nu);
      const double nb = p_.nu * p_.beta;
      real_nodes([&](std::int64_t n) { Lu[n] -= nb * u[n]; });
      zero_padding(Lu);
      return;
    }
    double* fa = extra_[0].data();
    double* ha = p_.same ? fa : extra_[4].data();
    factor(p_.f, p_.f_value, u, fa);
    if (!p_.same) factor(p_.h, p_.h_value, u, ha);
    double* t1 = extra_[1].data();
    double* c1 = extra_[2].data();
    double* c2 = extra_[3].data();
    const double* f = fa;
    const double* h = ha;
    if (p_.same) {
      real_nodes([&](std::int64_t n) { t1[n] = f[n] * u[n]; });
      convolve(t1, c1, p_.nu);
      convolve(f, c2, p_.nu);
      real_nodes([&](std::int64_t n) { Lu[n] = f[n] * c1[n] - f[n] * u[n] * c2[n]; });
    } else {
      double* c3 = extra_[5].data();
      double* c4 = extra_[6].data();
      real_nodes([&](std::int64_t n) { t1[n] = h[n] * u[n]; });
      convolve(t1, c1, 0.5 * p_.nu);
      convolve(h, c2, 0.5 * p_.nu);
      real_nodes([&](std::int64_t n) { t1[n] = f[n] * u[n]; });
      convolve(t1, c3, 0.5 * p_.nu);
      convolve(f, c4, 0.5 * p_.nu);
      real_nodes([&](std::int64_t n) {
        Lu[n] = f[n] * c1[n] - f[n] * u[n] * c2[n] + h[n] * c3[n] - h[n] * u[n] * c4[n];
      });
    }
    zero_padding(Lu);
  }

  void fused_euler() override {
    fft_->forward();
    multiply(1.0);
    fft_->backward();
    double* u = buf(Slot::u);
    double* w = buf(Slot::work);
    const double* r = p_.source ? buf(Slot::r) : nullptr;
    const double a = p_.fused_a;
    real_nodes([&](std::int64_t i) {
      const double v = r ? p_.chi[std::size_t(i)] * (a * u[i] + w[i] + r[i]) : p_.chi[std::size_t(i)] * (a * u[i] + w[i]);
      u[i] = v;
      w[i] = v;
    });
  }

  void update(Slot out_s, Slot base_s, Slot k_s, double h, bool omega_only) override {
    double* out = buf(out_s);
    const double* base = buf(base_s);
    const double* K = buf(k_s);
    masked(omega_only, [&](std::int64_t m) { out[m] = base[m] + h * K[m]; });
  }

  void accumulate(Slot acc_s, Slot k_s, double s, bool first, bool omega_only) override {
    double* A = buf(acc_s);
    const double* K = buf(k_s);
    masked(omega_only, [&](std::int64_t m) { A[m] = first ? s * K[m] : A[m] + s * K[m]; });
  }

  void add_on_omega(Slot k_s, Slot r_s) override {
    double* K = buf(k_s);
    const double* r = buf(r_s);
    for (std::int64_t m : p_.omega) K[m] += r[m];
  }

  void penalize(Slot k_s, Slot u_s, Slot w_s, double ie) override {
    double* K = buf(k_s);
    const double* U = buf(u_s);
    const double* W = buf(w_s);
    real_nodes([&](std::int64_t m) {
      if (p_.chi[std::size_t(m)] == 0.0) K[m] -= ie * (U[m] - W[m]);
    });
  }

  double max_abs_diff_omega(Slot s, const double* packed) override {
    const double* a = buf(s);
    double e = 0;
    for (std::size_t q = 0; q < p_.omega.size(); ++q) e = std::max(e, std::abs(a[p_.omega[q]] - packed[q]));
    return e;
  }
  double sum_omega(Slot s) override {
    const double* a = buf(s);
    double m = 0;
    for (std::int64_t q : p_.omega) m += a[q];
    return m;
  }
  void gather(Slot s, const std::vector<std::int64_t>& nodes, double* out) override {
    for (std::size_t k = 0; k < nodes.size(); ++k) out[k] = buf(s)[nodes[k]];
  }
  void synchronize() override {}
  std::string description() const override { return "host reference engine (FFTW, 1 thread)"; }

 private:
  double* buf(Slot s) {
    auto it = bufs_.find(s);
    if (it == bufs_.end()) it = bufs_.emplace(s, AlignedBuffer(p_.padded_size)).first;
    return it->second.data();
  }
  template <class F>
  void real_nodes(F&& f) {
    const std::int64_t nx = p_.cells[0], rows = p_.cells[1] * p_.cells[2], px = p_.padded_x;
    for (std::int64_t r = 0; r < rows; ++r)
      for (std::int64_t i = 0; i < nx; ++i) f(r * px + i);
  }
  template <class F>
  void masked(bool omega_only, F&& f) {
    if (omega_only) {
      for (std::int64_t m : p_.omega) f(m);
    } else {
      real_nodes(f);
    }
  }
  void zero_padding(double* a) {
    const std::int64_t nx = p_.cells[0], rows = p_.cells[1] * p_.cells[2], px = p_.padded_x;
    for (std::int64_t r = 0; r < rows; ++r)
      for (std::int64_t i = nx; i < px; ++i) a[r * px + i] = 0.0;
  }
  void factor(DeviceFactor kind, double value, const double* u, double* out) {
    real_nodes([&](std::int64_t n) { out[n] = kind == DeviceFactor::identity ? u[n] : value; });
  }
  void multiply(double scale) {
    fftw_complex* c = fft_->spectrum();
    for (std::int64_t k = 0; k < p_.spectral_size; ++k) {
      const double m = scale * p_.symbol[std::size_t(k)];
      c[k][0] *= m;
      c[k][1] *= m;
    }
  }
  // out = scale dV (mu * in) on the real nodes.
  void convolve(const double* in, double* out, double scale) {
    double* b = buf(Slot::work);
    real_nodes([&](std::int64_t n) { b[n] = in[n]; });
    fft_->forward();
    multiply(scale);
    fft_->backward();
    real_nodes([&](std::int64_t n) { out[n] = b[n]; });
  }

  DevicePlan p_;
  Grid g_;
  std::map<Slot, AlignedBuffer> bufs_;
  std::unique_ptr<FftPair> fft_;
  std::vector<double> c_;
  std::vector<std::vector<double>> extra_;
};

}  // namespace

std::unique_ptr<DeviceEngine> make_host_engine(const DevicePlan& plan) { return std::make_unique<HostEngine>(plan); }

#ifndef HORIZON_HAVE_CUDA
std::unique_ptr<DeviceEngine> make_cuda_engine(const DevicePlan&) {
  throw std::logic_error("make_cuda_engine: the CUDA backend is not compiled in");
}
#endif

}  // namespace horizon::diffusion
