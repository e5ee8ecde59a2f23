// The CUDA device engine: cuFFT D2Z/Z2D on the padded layout, fused update, masks, EC maps and reductions on the GPU.
#include <cuda_runtime.h>
#include <cufft.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cuda_check.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/diffusion/device_engine.hpp"
#include "horizon/diffusion/nonlinear_terms.hpp"

namespace horizon {
namespace engine {

int cuda_device_count(std::string* why) {
  int n = 0;
  cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) {
    if (why) *why = cudaGetErrorString(e);
    (void)cudaGetLastError();  // clear the sticky-free error state
    return 0;
  }
  if (n == 0 && why) *why = "the CUDA runtime reports no device";
  return n;
}

std::string cuda_device_description() {
  if (cuda_device_count() == 0) return "";
  cudaDeviceProp p{};
  if (cudaGetDeviceProperties(&p, 0) != cudaSuccess) return "";
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s, %.1f GiB, sm_%d%d", p.name, double(p.totalGlobalMem) / (1024.0 * 1024 * 1024),
                p.major, p.minor);
  return buf;
}

}  // namespace engine

namespace diffusion {

using engine::cuda_device_count;
using engine::cuda_device_description;
namespace {

using cuda_detail::check;
using cuda_detail::check_fft;
void check_launch(const char* what) { check(cudaGetLastError(), what); }

constexpr int kThreads = 256;
constexpr int kReduceBlocks = 1024;

int blocks_for(std::int64_t n) { return int(std::max<std::int64_t>(1, std::min<std::int64_t>((n + kThreads - 1) / kThreads, 1 << 20))); }

// The real nodes of a padded array: x threads along a row, y blocks over rows (grid-stride both ways).
struct Rows {
  std::int64_t nx, rows, px;
};
dim3 row_grid(const Rows& r) {
  return dim3(unsigned((r.nx + 127) / 128), unsigned(std::min<std::int64_t>(r.rows, 65535)));
}
#define FOR_REAL_NODES(R, n)                                                                          \
  for (std::int64_t row_ = blockIdx.y; row_ < (R).rows; row_ += gridDim.y)                           \
    for (std::int64_t i_ = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; i_ < (R).nx;          \
         i_ += std::int64_t(gridDim.x) * blockDim.x)                                                  \
      if (const std::int64_t n = row_ * (R).px + i_; true)

__global__ void k_copy_real(Rows R, const double* in, double* out) {
  FOR_REAL_NODES(R, n) out[n] = in[n];
}
__global__ void k_zero_padding(Rows R, double* a) {
  for (std::int64_t row = blockIdx.y; row < R.rows; row += gridDim.y)
    for (std::int64_t i = R.nx + threadIdx.x; i < R.px; i += blockDim.x) a[row * R.px + i] = 0.0;
}
__global__ void k_spectral_scale(std::int64_t ns, cufftDoubleComplex* c, const double* sym, double scale) {
  for (std::int64_t k = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; k < ns; k += std::int64_t(gridDim.x) * blockDim.x) {
    const double m = scale * sym[k];
    c[k].x *= m;
    c[k].y *= m;
  }
}
__global__ void k_linear_finish(Rows R, const double* b, const double* u, double* Lu, double nb) {
  FOR_REAL_NODES(R, n) Lu[n] = b[n] - nb * u[n];
}
__global__ void k_factor(Rows R, const double* u, double* out, int identity, double value) {
  FOR_REAL_NODES(R, n) out[n] = identity ? u[n] : value;
}
__global__ void k_product(Rows R, const double* a, const double* b, double* out) {
  FOR_REAL_NODES(R, n) out[n] = a[n] * b[n];
}
__global__ void k_nl_same(Rows R, const double* f, const double* u, const double* c1, const double* c2, double* Lu) {
  FOR_REAL_NODES(R, n) Lu[n] = nonlinear_same(f[n], u[n], c1[n], c2[n]);
}
__global__ void k_nl_general(Rows R, const double* f, const double* h, const double* u, const double* c1,
                             const double* c2, const double* c3, const double* c4, double* Lu) {
  FOR_REAL_NODES(R, n) Lu[n] = nonlinear_pair(f[n], h[n], u[n], c1[n], c2[n], c3[n], c4[n]);
}
__global__ void k_fused(Rows R, const unsigned char* chi, double* u, double* w, const double* r, double a) {
  FOR_REAL_NODES(R, n) {
    const double v = chi[n] ? (r ? a * u[n] + w[n] + r[n] : a * u[n] + w[n]) : 0.0;
    u[n] = v;
    w[n] = v;
  }
}
__global__ void k_update(Rows R, const unsigned char* chi, int omega_only, double* out, const double* base,
                         const double* K, double h) {
  FOR_REAL_NODES(R, n) if (!omega_only || chi[n]) out[n] = base[n] + h * K[n];
}
__global__ void k_accumulate(Rows R, const unsigned char* chi, int omega_only, double* A, const double* K, double s,
                             int first) {
  FOR_REAL_NODES(R, n) if (!omega_only || chi[n]) A[n] = first ? s * K[n] : A[n] + s * K[n];
}
__global__ void k_add_masked(Rows R, const unsigned char* chi, double* K, const double* r) {
  FOR_REAL_NODES(R, n) if (chi[n]) K[n] += r[n];
}
__global__ void k_penalize(Rows R, const unsigned char* chi, double* K, const double* U, const double* W, double ie) {
  FOR_REAL_NODES(R, n) if (!chi[n]) K[n] -= ie * (U[n] - W[n]);
}
__global__ void k_scatter(std::int64_t m, const std::int64_t* idx, const double* packed, double scale, double* out) {
  for (std::int64_t q = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; q < m; q += std::int64_t(gridDim.x) * blockDim.x)
    out[idx[q]] = scale * packed[q];
}
__global__ void k_gather(std::int64_t m, const std::int64_t* idx, const double* in, double* out) {
  for (std::int64_t q = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; q < m; q += std::int64_t(gridDim.x) * blockDim.x)
    out[q] = in[idx[q]];
}
__global__ void k_constrain(std::int64_t ng, const std::int64_t* gamma, const std::int64_t* ptr, const std::int64_t* idx,
                            const double* w, const double* c, double* u, double* also) {
  for (std::int64_t k = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; k < ng; k += std::int64_t(gridDim.x) * blockDim.x) {
    double v = c[k];
    for (std::int64_t q = ptr[k]; q < ptr[k + 1]; ++q) v += w[q] * u[idx[q]];
    u[gamma[k]] = v;
    if (also) also[gamma[k]] = v;
  }
}
__global__ void k_zero_list(std::int64_t m, const std::int64_t* idx, double* u, double* also) {
  for (std::int64_t q = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; q < m; q += std::int64_t(gridDim.x) * blockDim.x) {
    u[idx[q]] = 0.0;
    if (also) also[idx[q]] = 0.0;
  }
}
// Block partials over the Omega list: mode 0 sum of s, mode 1 max |s - packed|.
__global__ void k_reduce_omega(std::int64_t m, const std::int64_t* idx, const double* s, const double* packed, int mode,
                               double* partial) {
  __shared__ double sh[kThreads];
  double acc = 0.0;
  for (std::int64_t q = std::int64_t(blockIdx.x) * blockDim.x + threadIdx.x; q < m; q += std::int64_t(gridDim.x) * blockDim.x) {
    const double v = s[idx[q]];
    if (mode == 0) acc += v;
    else acc = fmax(acc, fabs(v - packed[q]));
  }
  sh[threadIdx.x] = acc;
  __syncthreads();
  for (int st = blockDim.x / 2; st > 0; st >>= 1) {
    if (threadIdx.x < st) sh[threadIdx.x] = mode == 0 ? sh[threadIdx.x] + sh[threadIdx.x + st] : fmax(sh[threadIdx.x], sh[threadIdx.x + st]);
    __syncthreads();
  }
  if (threadIdx.x == 0) partial[blockIdx.x] = sh[0];
}

template <class T>
struct DeviceArray {
  T* p = nullptr;
  std::int64_t n = 0;
  DeviceArray() = default;
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  ~DeviceArray() {
    if (p) cudaFree(p);
  }
  void alloc(std::int64_t count, const char* what) {
    n = count;
    check(cudaMalloc(reinterpret_cast<void**>(&p), sizeof(T) * std::size_t(std::max<std::int64_t>(count, 1))), what);
    check(cudaMemset(p, 0, sizeof(T) * std::size_t(std::max<std::int64_t>(count, 1))), what);
  }
  void upload(const std::vector<T>& v, const char* what) {
    alloc(std::int64_t(v.size()), what);
    if (!v.empty()) check(cudaMemcpy(p, v.data(), sizeof(T) * v.size(), cudaMemcpyHostToDevice), what);
  }
};

class CudaEngine final : public DeviceEngine {
 public:
  explicit CudaEngine(const DevicePlan& p) : p_(p), R_{p.cells[0], p.cells[1] * p.cells[2], p.padded_x} {
    std::string why;
    if (cuda_device_count(&why) == 0)
      throw RuntimeError("backend cuda: no usable CUDA device (" + why + "); run with backend cpu");
    check(cudaSetDevice(0), "cudaSetDevice");
    size_t free_b = 0, total_b = 0;
    check(cudaMemGetInfo(&free_b, &total_b), "cudaMemGetInfo");
    const std::size_t need = p.field_bytes() + std::size_t(p.padded_size) * sizeof(double);  // + cuFFT work (about one field)
    if (need > free_b)
      throw RuntimeError("backend cuda: the grid needs about " + std::to_string(need >> 20) + " MiB of device memory, " +
                         std::to_string(free_b >> 20) + " MiB are free");
    for (DeviceSlot s : {DeviceSlot::u, DeviceSlot::work}) field(s);
    if (p.generic_buffers) field(DeviceSlot::k);
    if (p.source) field(DeviceSlot::r);
    std::vector<unsigned char> mask(p.chi.size());
    for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = p.chi[i] != 0.0;
    chi_.upload(mask, "mask");
    sym_.upload(p.symbol, "symbol");
    omega_.upload(p.omega, "omega list");
    gamma_.upload(p.gamma, "gamma list");
    gap_.upload(p.gap, "gap list");
    ptr_.upload(p.ptr, "constraint pointers");
    idx_.upload(p.idx, "constraint indices");
    w_.upload(p.w, "constraint weights");
    c_.alloc(std::int64_t(p.gamma.size()), "constraint offsets");
    packed_.alloc(std::int64_t(p.omega.size()), "omega scratch");
    partial_.alloc(kReduceBlocks, "reduction partials");
    if (p.nonlinear)
      for (int i = 0; i < (p.same ? 4 : 7); ++i) extra_[i].alloc(p.padded_size, "nonlinear scratch");
    switch (p.dim) {
      case 1:
        check_fft(cufftPlan1d(&fwd_, int(p.cells[0]), CUFFT_D2Z, 1), "cufftPlan1d");
        check_fft(cufftPlan1d(&bwd_, int(p.cells[0]), CUFFT_Z2D, 1), "cufftPlan1d");
        break;
      case 2:
        check_fft(cufftPlan2d(&fwd_, int(p.cells[1]), int(p.cells[0]), CUFFT_D2Z), "cufftPlan2d");
        check_fft(cufftPlan2d(&bwd_, int(p.cells[1]), int(p.cells[0]), CUFFT_Z2D), "cufftPlan2d");
        break;
      default:
        check_fft(cufftPlan3d(&fwd_, int(p.cells[2]), int(p.cells[1]), int(p.cells[0]), CUFFT_D2Z), "cufftPlan3d");
        check_fft(cufftPlan3d(&bwd_, int(p.cells[2]), int(p.cells[1]), int(p.cells[0]), CUFFT_Z2D), "cufftPlan3d");
    }
    planned_ = true;
  }
  ~CudaEngine() override {
    if (planned_) {
      cufftDestroy(fwd_);
      cufftDestroy(bwd_);
    }
  }

  void upload(DeviceSlot s, const double* h) override {
    check(cudaMemcpy(field(s), h, bytes(), cudaMemcpyHostToDevice), "upload");
  }
  void download(DeviceSlot s, double* h) override {
    check(cudaMemcpy(h, field(s), bytes(), cudaMemcpyDeviceToHost), "download");
  }
  void copy(DeviceSlot d, DeviceSlot s) override { check(cudaMemcpy(field(d), field(s), bytes(), cudaMemcpyDeviceToDevice), "copy"); }
  void set_offsets(const double* c) override {
    if (!p_.gamma.empty())
      check(cudaMemcpy(c_.p, c, sizeof(double) * p_.gamma.size(), cudaMemcpyHostToDevice), "constraint offsets");
  }
  void set_omega(DeviceSlot s, const double* packed, double scale) override {
    const std::int64_t m = std::int64_t(p_.omega.size());
    if (m == 0) return;
    check(cudaMemcpy(packed_.p, packed, sizeof(double) * std::size_t(m), cudaMemcpyHostToDevice), "omega values");
    k_scatter<<<blocks_for(m), kThreads>>>(m, omega_.p, packed_.p, scale, field(s));
    check_launch("scatter");
  }
  void constrain(DeviceSlot s, bool also_work) override {
    double* u = field(s);
    double* also = also_work ? field(DeviceSlot::work) : nullptr;
    const std::int64_t ng = std::int64_t(p_.gamma.size()), nl = std::int64_t(p_.gap.size());
    if (ng) k_constrain<<<blocks_for(ng), kThreads>>>(ng, gamma_.p, ptr_.p, idx_.p, w_.p, c_.p, u, also);
    if (nl) k_zero_list<<<blocks_for(nl), kThreads>>>(nl, gap_.p, u, also);
    check_launch("constraints");
  }
  void apply_operator(DeviceSlot in_s, DeviceSlot out_s) override {
    const double* u = field(in_s);
    double* Lu = field(out_s);
    const dim3 G = row_grid(R_);
    if (!p_.nonlinear) {
      convolve(u, nullptr, p_.nu);
      k_linear_finish<<<G, 128>>>(R_, field(DeviceSlot::work), u, Lu, p_.nu * p_.beta);
      k_zero_padding<<<dim3(1, G.y), 32>>>(R_, Lu);
      check_launch("linear operator");
      return;
    }
    double* fa = extra_[0].p;
    double* ha = p_.same ? fa : extra_[4].p;
    double *t1 = extra_[1].p, *c1 = extra_[2].p, *c2 = extra_[3].p;
    k_factor<<<G, 128>>>(R_, u, fa, p_.f == DeviceFactor::identity, p_.f_value);
    if (!p_.same) k_factor<<<G, 128>>>(R_, u, ha, p_.h == DeviceFactor::identity, p_.h_value);
    if (p_.same) {
      k_product<<<G, 128>>>(R_, fa, u, t1);
      convolve(t1, c1, p_.nu);
      convolve(fa, c2, p_.nu);
      k_nl_same<<<G, 128>>>(R_, fa, u, c1, c2, Lu);
    } else {
      double *c3 = extra_[5].p, *c4 = extra_[6].p;
      k_product<<<G, 128>>>(R_, ha, u, t1);
      convolve(t1, c1, 0.5 * p_.nu);
      convolve(ha, c2, 0.5 * p_.nu);
      k_product<<<G, 128>>>(R_, fa, u, t1);
      convolve(t1, c3, 0.5 * p_.nu);
      convolve(fa, c4, 0.5 * p_.nu);
      k_nl_general<<<G, 128>>>(R_, fa, ha, u, c1, c2, c3, c4, Lu);
    }
    k_zero_padding<<<dim3(1, G.y), 32>>>(R_, Lu);
    check_launch("nonlinear operator");
  }
  void fused_euler(double symbol_scale, double a) override {
    double* w = field(DeviceSlot::work);
    transform_scale(symbol_scale);
    k_fused<<<row_grid(R_), 128>>>(R_, chi_.p, field(DeviceSlot::u), w, p_.source ? field(DeviceSlot::r) : nullptr, a);
    check_launch("fused update");
  }
  void update(DeviceSlot out, DeviceSlot base, DeviceSlot k, double h, bool omega_only) override {
    k_update<<<row_grid(R_), 128>>>(R_, chi_.p, omega_only, field(out), field(base), field(k), h);
    check_launch("update");
  }
  void accumulate(DeviceSlot acc, DeviceSlot k, double s, bool first, bool omega_only) override {
    k_accumulate<<<row_grid(R_), 128>>>(R_, chi_.p, omega_only, field(acc), field(k), s, first);
    check_launch("accumulate");
  }
  void add_on_omega(DeviceSlot k, DeviceSlot r) override {
    k_add_masked<<<row_grid(R_), 128>>>(R_, chi_.p, field(k), field(r));
    check_launch("source");
  }
  void penalize(DeviceSlot k, DeviceSlot u, DeviceSlot w, double ie) override {
    k_penalize<<<row_grid(R_), 128>>>(R_, chi_.p, field(k), field(u), field(w), ie);
    check_launch("penalty");
  }
  double max_abs_diff_omega(DeviceSlot s, const double* packed) override {
    const std::int64_t m = std::int64_t(p_.omega.size());
    if (m == 0) return 0.0;
    check(cudaMemcpy(packed_.p, packed, sizeof(double) * std::size_t(m), cudaMemcpyHostToDevice), "exact values");
    return reduce(s, 1);
  }
  double sum_omega(DeviceSlot s) override { return reduce(s, 0); }
  void gather(DeviceSlot s, const std::vector<std::int64_t>& nodes, double* out) override {
    if (nodes != gather_nodes_) {
      gather_nodes_ = nodes;
      gidx_.upload(nodes, "probe indices");
      gout_.alloc(std::int64_t(nodes.size()), "probe values");
    }
    const std::int64_t m = std::int64_t(nodes.size());
    k_gather<<<blocks_for(m), kThreads>>>(m, gidx_.p, field(s), gout_.p);
    check_launch("gather");
    check(cudaMemcpy(out, gout_.p, sizeof(double) * std::size_t(m), cudaMemcpyDeviceToHost), "probe values");
  }
  void synchronize() override { check(cudaDeviceSynchronize(), "synchronize"); }
  std::string description() const override { return "cuda: " + cuda_device_description(); }

 private:
  std::size_t bytes() const { return sizeof(double) * std::size_t(p_.padded_size); }
  double* field(DeviceSlot s) {
    auto& a = fields_[s];
    if (!a.p) a.alloc(p_.padded_size, "field");
    return a.p;
  }
  // r2c(work), times scale * symbol, c2r(work), in place.
  void transform_scale(double scale) {
    double* w = field(DeviceSlot::work);
    auto* c = reinterpret_cast<cufftDoubleComplex*>(w);
    check_fft(cufftExecD2Z(fwd_, w, c), "cufftExecD2Z");
    k_spectral_scale<<<blocks_for(p_.spectral_size), kThreads>>>(p_.spectral_size, c, sym_.p, scale);
    check_launch("spectral multiply");
    check_fft(cufftExecZ2D(bwd_, c, w), "cufftExecZ2D");
  }
  // out = scale dV (mu * in) on the real nodes; out == nullptr: leave the result in work.
  void convolve(const double* in, double* out, double scale) {
    const dim3 G = row_grid(R_);
    double* w = field(DeviceSlot::work);
    k_copy_real<<<G, 128>>>(R_, in, w);
    transform_scale(scale);
    if (out) k_copy_real<<<G, 128>>>(R_, w, out);
    check_launch("convolution");
  }
  double reduce(DeviceSlot s, int mode) {
    const std::int64_t m = std::int64_t(p_.omega.size());
    const int nb = int(std::min<std::int64_t>(kReduceBlocks, (m + kThreads - 1) / kThreads));
    if (nb == 0) return 0.0;
    k_reduce_omega<<<nb, kThreads>>>(m, omega_.p, field(s), packed_.p, mode, partial_.p);
    check_launch("reduction");
    std::vector<double> h(static_cast<std::size_t>(nb));
    check(cudaMemcpy(h.data(), partial_.p, sizeof(double) * h.size(), cudaMemcpyDeviceToHost), "reduction");
    double r = 0.0;
    for (double v : h) r = mode == 0 ? r + v : std::max(r, v);
    return r;
  }

  DevicePlan p_;
  Rows R_;
  std::map<DeviceSlot, DeviceArray<double>> fields_;
  DeviceArray<unsigned char> chi_;
  DeviceArray<double> sym_, w_, c_, packed_, partial_, gout_;
  DeviceArray<std::int64_t> omega_, gamma_, gap_, ptr_, idx_, gidx_;
  DeviceArray<double> extra_[7];
  std::vector<std::int64_t> gather_nodes_;
  cufftHandle fwd_{}, bwd_{};
  bool planned_ = false;
};

}  // namespace

std::unique_ptr<DeviceEngine> make_cuda_engine(const DevicePlan& plan) { return std::make_unique<CudaEngine>(plan); }

}  // namespace diffusion
}  // namespace horizon
