// The CUDA backend's error checks: every CUDA runtime and cuFFT call's status into a RuntimeError naming the call.
#pragma once
#include <cuda_runtime.h>
#include <cufft.h>

#include <string>

#include "horizon/core/errors.hpp"

namespace horizon::cuda_detail {

inline void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw RuntimeError(std::string("backend cuda: ") + what + ": " + cudaGetErrorString(e));
}
inline void check_fft(cufftResult r, const char* what) {
  if (r != CUFFT_SUCCESS) throw RuntimeError(std::string("backend cuda: ") + what + ": cuFFT error " + std::to_string(int(r)));
}

}  // namespace horizon::cuda_detail
