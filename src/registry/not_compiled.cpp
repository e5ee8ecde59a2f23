// Stand-ins for the optional backends when they are not compiled in (MPI: HORIZON_WITH_MPI, CUDA: HORIZON_WITH_CUDA).
#include "horizon/core/errors.hpp"
#include "horizon/diffusion/device_engine.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/engine/cuda_convolution.hpp"
#include "horizon/engine/decomposition.hpp"

namespace horizon {

#ifndef HORIZON_WITH_MPI
std::unique_ptr<engine::Decomposition> engine::make_slab_decomposition(const Grid&, std::int64_t) {
  throw RuntimeError(backend_unavailable_reason(Backend::mpi));
}
#endif

#ifndef HORIZON_WITH_CUDA
int engine::cuda_device_count(std::string* why) {
  if (why) *why = "the CUDA backend is not compiled in";
  return 0;
}
std::string engine::cuda_device_description() { return ""; }
std::unique_ptr<diffusion::DeviceEngine> diffusion::make_cuda_engine(const diffusion::DevicePlan&) {
  throw RuntimeError(engine::backend_unavailable_reason(engine::Backend::cuda));
}
template <class T>
std::unique_ptr<engine::BasicConvolution<T>> engine::make_cuda_convolution(const Grid&) {
  throw RuntimeError(engine::backend_unavailable_reason(engine::Backend::cuda));
}
template std::unique_ptr<engine::BasicConvolution<double>> engine::make_cuda_convolution<double>(const Grid&);
template std::unique_ptr<engine::BasicConvolution<float>> engine::make_cuda_convolution<float>(const Grid&);
#endif

}  // namespace horizon
