// The cuFFT convolution backend: host padded arrays copied to one device buffer, transformed in place, copied back.
#include <cuda_runtime.h>
#include <cufft.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstddef>
#include <string>
#include <vector>

#include "cuda_check.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/engine/cuda_convolution.hpp"

namespace horizon::engine {
namespace {

using cuda_detail::check;
using cuda_detail::check_fft;

// The cuFFT types and in-place executions of precision T (the real array and its spectrum share one buffer).
template <class T>
struct Cufft;
template <>
struct Cufft<double> {
  static constexpr cufftType r2c = CUFFT_D2Z, c2r = CUFFT_Z2D;
  static constexpr const char* r2c_name = "cufftExecD2Z";
  static constexpr const char* c2r_name = "cufftExecZ2D";
  static cufftResult forward(cufftHandle p, double* a) { return cufftExecD2Z(p, a, reinterpret_cast<cufftDoubleComplex*>(a)); }
  static cufftResult backward(cufftHandle p, double* a) { return cufftExecZ2D(p, reinterpret_cast<cufftDoubleComplex*>(a), a); }
};
template <>
struct Cufft<float> {
  static constexpr cufftType r2c = CUFFT_R2C, c2r = CUFFT_C2R;
  static constexpr const char* r2c_name = "cufftExecR2C";
  static constexpr const char* c2r_name = "cufftExecC2R";
  static cufftResult forward(cufftHandle p, float* a) { return cufftExecR2C(p, a, reinterpret_cast<cufftComplex*>(a)); }
  static cufftResult backward(cufftHandle p, float* a) { return cufftExecC2R(p, reinterpret_cast<cufftComplex*>(a), a); }
};

// Owners (freed on destruction, also when the constructor throws half way).
struct DeviceBytes {
  void* p = nullptr;
  DeviceBytes() = default;
  DeviceBytes(const DeviceBytes&) = delete;
  DeviceBytes& operator=(const DeviceBytes&) = delete;
  ~DeviceBytes() {
    if (p) cudaFree(p);
  }
  void alloc(std::size_t bytes, const char* what) { check(cudaMalloc(&p, std::max<std::size_t>(bytes, 1)), what); }
};
struct Plan {
  cufftHandle h = 0;
  bool made = false;
  Plan() = default;
  Plan(const Plan&) = delete;
  Plan& operator=(const Plan&) = delete;
  ~Plan() {
    if (made) cufftDestroy(h);
  }
  void create() {
    check_fft(cufftCreate(&h), "cufftCreate");
    made = true;
    check_fft(cufftSetAutoAllocation(h, 0), "cufftSetAutoAllocation");  // one work area shared by both plans
  }
};

using Clock = std::chrono::steady_clock;

template <class T>
class CudaConvolution final : public BasicConvolution<T> {
 public:
  explicit CudaConvolution(const Grid& g) : g_(g), np_(g.padded_size()), ns_(g.spectral_size()) {
    if (g.dim < 1 || g.dim > 3) throw RuntimeError("backend cuda: the grid must be 1D, 2D or 3D");
    if (g.first[0] != 0 || g.first[1] != 0 || g.first[2] != 0)
      throw RuntimeError("backend cuda: the cuFFT convolution transforms the whole grid (a serial decomposition)");
    for (int a = 0; a < 3; ++a)
      if (g.cells[std::size_t(a)] < 1 || g.cells[std::size_t(a)] > INT_MAX)
        throw RuntimeError("backend cuda: cells[" + std::to_string(a) + "] = " + std::to_string(g.cells[std::size_t(a)]) +
                           " is outside cuFFT's plan sizes");
    std::string why;
    if (cuda_device_count(&why) == 0)
      throw RuntimeError("backend cuda: no usable CUDA device (" + why + "); run with backend cpu");
    check(cudaSetDevice(0), "cudaSetDevice");

    // The same transforms as the serial FFTW plans: dimensions slowest first (z, y, x), in place on the padded rows.
    const int nx = int(g.cells[0]), ny = int(g.cells[1]), nz = int(g.cells[2]);
    std::size_t wf = 0, wb = 0;
    fwd_.create();
    bwd_.create();
    switch (g.dim) {
      case 1:
        check_fft(cufftMakePlan1d(fwd_.h, nx, Cufft<T>::r2c, 1, &wf), "cufftMakePlan1d");
        check_fft(cufftMakePlan1d(bwd_.h, nx, Cufft<T>::c2r, 1, &wb), "cufftMakePlan1d");
        break;
      case 2:
        check_fft(cufftMakePlan2d(fwd_.h, ny, nx, Cufft<T>::r2c, &wf), "cufftMakePlan2d");
        check_fft(cufftMakePlan2d(bwd_.h, ny, nx, Cufft<T>::c2r, &wb), "cufftMakePlan2d");
        break;
      default:
        check_fft(cufftMakePlan3d(fwd_.h, nz, ny, nx, Cufft<T>::r2c, &wf), "cufftMakePlan3d");
        check_fft(cufftMakePlan3d(bwd_.h, nz, ny, nx, Cufft<T>::c2r, &wb), "cufftMakePlan3d");
    }
    const std::size_t buffer = sizeof(T) * std::size_t(this->spectrum_values()), work = std::max(wf, wb);
    std::size_t free_b = 0, total_b = 0;
    check(cudaMemGetInfo(&free_b, &total_b), "cudaMemGetInfo");
    if (buffer + work > free_b)
      throw RuntimeError("backend cuda: the transforms need " + std::to_string((buffer + work) >> 20) +
                         " MiB of device memory, " + std::to_string(free_b >> 20) + " MiB are free");
    data_.alloc(buffer, "cudaMalloc (transform buffer)");
    if (work > 0) {
      work_.alloc(work, "cudaMalloc (cuFFT work area)");
      check_fft(cufftSetWorkArea(fwd_.h, work_.p), "cufftSetWorkArea");
      check_fft(cufftSetWorkArea(bwd_.h, work_.p), "cufftSetWorkArea");
    }
  }

  const Grid& global() const override { return g_; }
  const Grid& local() const override { return g_; }
  std::int64_t spectral_size() const override { return ns_; }
  double seconds() const override { return seconds_; }

  void forward(const T* in, T* spectrum) override {
    const auto t0 = Clock::now();
    T* d = device();
    check(cudaMemcpy(d, in, sizeof(T) * std::size_t(np_), cudaMemcpyHostToDevice), "cudaMemcpy (host to device)");
    check_fft(Cufft<T>::forward(fwd_.h, d), Cufft<T>::r2c_name);
    check(cudaMemcpy(spectrum, d, sizeof(T) * std::size_t(2 * ns_), cudaMemcpyDeviceToHost), "cudaMemcpy (device to host)");
    check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
    seconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
  }

  void backward(T* spectrum, T* out) override {
    const auto t0 = Clock::now();
    T* d = device();
    check(cudaMemcpy(d, spectrum, sizeof(T) * std::size_t(2 * ns_), cudaMemcpyHostToDevice), "cudaMemcpy (host to device)");
    check_fft(Cufft<T>::backward(bwd_.h, d), Cufft<T>::c2r_name);
    check(cudaMemcpy(out, d, sizeof(T) * std::size_t(np_), cudaMemcpyDeviceToHost), "cudaMemcpy (device to host)");
    check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
    seconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
  }

  // forward, the multiplier on the host (as the serial backend multiplies), backward. in == out is allowed.
  void convolve(const T* in, T* out, const T* m) override {
    if (scratch_.empty()) scratch_.resize(std::size_t(this->spectrum_values()));  // only when convolve() is used
    T* s = scratch_.data();
    forward(in, s);
    for (std::int64_t q = 0; q < ns_; ++q) {
      s[2 * q] *= m[q];
      s[2 * q + 1] *= m[q];
    }
    backward(s, out);
  }

  std::vector<double> transform_real(const std::function<void(double*)>& sample) override { return part(sample, 0); }
  std::vector<double> transform_imag(const std::function<void(double*)>& sample) override { return part(sample, 1); }

 private:
  T* device() const { return static_cast<T*>(data_.p); }

  // Re (which = 0) or Im (which = 1) of r2c(sample), the sample rounded to T as the serial backend does.
  std::vector<double> part(const std::function<void(double*)>& sample, int which) {
    std::vector<double> a(static_cast<std::size_t>(np_), 0.0), values(static_cast<std::size_t>(ns_));
    sample(a.data());
    std::vector<T> b(static_cast<std::size_t>(this->spectrum_values()), T(0));
    T* pb = b.data();
    for (std::int64_t n = 0; n < np_; ++n) pb[n] = static_cast<T>(a[static_cast<std::size_t>(n)]);
    forward(pb, pb);
    for (std::int64_t q = 0; q < ns_; ++q) values[static_cast<std::size_t>(q)] = static_cast<double>(pb[2 * q + which]);
    return values;
  }

  Grid g_;
  std::int64_t np_, ns_;
  Plan fwd_, bwd_;
  DeviceBytes data_, work_;
  std::vector<T> scratch_;
  double seconds_ = 0;
};

}  // namespace

template <class T>
std::unique_ptr<BasicConvolution<T>> make_cuda_convolution(const Grid& g) {
  return std::make_unique<CudaConvolution<T>>(g);
}
template std::unique_ptr<BasicConvolution<double>> make_cuda_convolution<double>(const Grid&);
template std::unique_ptr<BasicConvolution<float>> make_cuda_convolution<float>(const Grid&);

}  // namespace horizon::engine
