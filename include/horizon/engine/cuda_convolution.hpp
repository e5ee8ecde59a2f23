// The cuFFT convolution backend (backend: cuda): host arrays in the serial padded layout, transforms on the device.
#pragma once
#include <memory>

#include "horizon/core/grid.hpp"
#include "horizon/engine/convolution.hpp"

namespace horizon::engine {

/// A BasicConvolution<T> (T = double: cuFFT D2Z/Z2D; float: R2C/C2R) on the whole grid `g` (1D, 2D or 3D, serial),
/// with exactly make_serial_convolution's contract: every array is a HOST array in the padded layout of `g`
/// (x fastest, rows of padded_x = 2 (N_x/2 + 1) values, g.padded_size() values), the spectrum in FFTW's r2c order
/// (interleaved re, im; spectral_size() = (N_x/2 + 1) N_y N_z complex values), unnormalised both ways. The plans and one
/// device buffer of spectrum_values() entries are made once here; each forward()/backward() copies the padded array to
/// the device, transforms it there in place and copies the result back (convolve() multiplies on the host, between the
/// two). seconds(): wall seconds in transforms, the copies included.
/// Throws RuntimeError (exit 1) when no CUDA device is usable, the device lacks the memory, or any CUDA/cuFFT call
/// fails (the message names the call); without CUDA compiled in (src/registry/not_compiled.cpp) the reason
/// backend_unavailable_reason(Backend::cuda).
template <class T>
std::unique_ptr<BasicConvolution<T>> make_cuda_convolution(const Grid& g);

}  // namespace horizon::engine
