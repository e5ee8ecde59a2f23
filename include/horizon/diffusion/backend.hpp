// Compute backends (`backend: cpu | mpi | cuda` in a deck, `--backend` on the command line): names, what is compiled in.
#pragma once
#include <string>
#include <vector>

namespace horizon {

enum class Backend { cpu, mpi, cuda };

/// Every backend name Horizon knows, compiled in or not: {"cpu", "mpi", "cuda"}.
const std::vector<std::string>& backend_names();
/// The backends this build contains (cpu always; mpi with HORIZON_ENABLE_MPI, cuda with HORIZON_ENABLE_CUDA).
std::vector<std::string> compiled_backends();
bool backend_compiled(Backend b);
/// "cpu" -> Backend::cpu, ...; throws InputError("backend 'x': ...") for an unknown name.
Backend parse_backend(const std::string& name);
std::string backend_name(Backend b);
/// Empty when `b` is compiled in, else the reason (an input error: exit code 2), e.g.
/// "backend 'cuda' is not compiled into this horizon (rebuild with -DHORIZON_ENABLE_CUDA=ON)".
std::string backend_unavailable_reason(Backend b);

/// Number of CUDA devices the runtime reports; 0 when CUDA is not compiled in or the runtime fails
/// (no driver, no device). `why` (if not null) receives the runtime's message when it fails.
int cuda_device_count(std::string* why = nullptr);
/// Name and memory of device 0 ("NVIDIA H100 80GB HBM3, 79.1 GiB"); empty without a device.
std::string cuda_device_description();

}  // namespace horizon
