// MPI slab layout (FFTW-MPI transposed r2c), distributed convolution, slab domain classification and halo exchange.
#include "horizon/mpi/slab.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>

#include "horizon/core/errors.hpp"

namespace horizon::mpi {
namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

void init_fftw_mpi_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    // The serial engine initialises FFTW's threads (once, in fft.cpp): make one tiny plan through it first,
    // as FFTW requires fftw_init_threads before fftw_mpi_init.
    Grid g1;
    g1.cells = {2, 1, 1};
    engine::AlignedBuffer b(g1.padded_size());
    engine::FftPair p(g1, b.data(), 1, engine::Planner::estimate);
    fftw_mpi_init();
  });
}

unsigned planner_flags(engine::Planner p) {
  switch (p) {
    case engine::Planner::estimate: return FFTW_ESTIMATE;
    case engine::Planner::measure: return FFTW_MEASURE;
    case engine::Planner::patient: return FFTW_PATIENT;
  }
  return FFTW_ESTIMATE;
}

}  // namespace

SlabLayout::SlabLayout(MPI_Comm c, const Grid& g, std::int64_t h) : comm(c), global(g), halo(h) {
  init_fftw_mpi_once();
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  if (g.dim < 2) throw RuntimeError("the MPI backend distributes 2D and 3D grids only");
  axis = g.dim - 1;
  n0 = g.cells[std::size_t(axis)];
  ptrdiff_t nc[3];
  for (int k = 0; k < g.dim; ++k) nc[k] = ptrdiff_t(g.cells[std::size_t(g.dim - 1 - k)]);
  nc[g.dim - 1] = ptrdiff_t(g.cells[0] / 2 + 1);  // r2c: the complex extent of the fastest axis
  ptrdiff_t ln0 = 0, l0s = 0, ln1 = 0, l1s = 0;
  alloc_complex = fftw_mpi_local_size_many_transposed(g.dim, nc, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK,
                                                      comm, &ln0, &l0s, &ln1, &l1s);
  start = l0s;
  count = ln0;
  spectral_local = ln1 * n0;
  for (int k = 2; k < g.dim; ++k) spectral_local *= nc[k];
  starts.resize(std::size_t(size));
  counts.resize(std::size_t(size));
  MPI_Allgather(&start, 1, MPI_INT64_T, starts.data(), 1, MPI_INT64_T, comm);
  MPI_Allgather(&count, 1, MPI_INT64_T, counts.data(), 1, MPI_INT64_T, comm);
  plane = g.padded_x() * (g.dim == 3 ? g.cells[1] : 1);
  plane_nodes = g.cells[0] * (g.dim == 3 ? g.cells[1] : 1);
  local = g;  // same lo: coordinates bit for bit the whole grid's (Grid::first)
  local.cells[std::size_t(axis)] = count;
  local.first[std::size_t(axis)] = start;
  ext = g;
  ext.cells[std::size_t(axis)] = count + 2 * halo;
  ext.first[std::size_t(axis)] = start - halo;
}

int SlabLayout::owner(std::int64_t p) const {
  for (int r = 0; r < size; ++r)
    if (p >= starts[std::size_t(r)] && p < starts[std::size_t(r)] + counts[std::size_t(r)]) return r;
  return -1;
}

SlabConvolution::SlabConvolution(const SlabLayout& s, int threads, engine::Planner planner) : s_(s), threads_(threads) {
  nbuf_ = 2 * std::max<std::int64_t>(s.alloc_complex, 1);
  buf_ = fftw_alloc_real(std::size_t(nbuf_));
  if (!buf_) throw RuntimeError("out of memory for the distributed FFT buffer");
  std::fill(buf_, buf_ + nbuf_, 0.0);
  const Grid& g = s.global;
  ptrdiff_t n[3];
  for (int k = 0; k < g.dim; ++k) n[k] = ptrdiff_t(g.cells[std::size_t(g.dim - 1 - k)]);
  const unsigned flags = planner_flags(planner);
  fftw_plan_with_nthreads(threads);
  {
    std::optional<engine::WisdomSetAside<double>> aside;  // an estimate plan independent of earlier measured ones
    if (planner == engine::Planner::estimate) aside.emplace();
    fwd_ = fftw_mpi_plan_many_dft_r2c(g.dim, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, buf_,
                                      reinterpret_cast<fftw_complex*>(buf_), s.comm, flags | FFTW_MPI_TRANSPOSED_OUT);
    bwd_ = fftw_mpi_plan_many_dft_c2r(g.dim, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK,
                                      reinterpret_cast<fftw_complex*>(buf_), buf_, s.comm, flags | FFTW_MPI_TRANSPOSED_IN);
  }
  if (!fwd_ || !bwd_) throw RuntimeError("FFTW-MPI planning failed");
}

SlabConvolution::~SlabConvolution() {
  if (fwd_) fftw_destroy_plan(fwd_);
  if (bwd_) fftw_destroy_plan(bwd_);
  if (buf_) fftw_free(buf_);
  if (spectrum2_) fftw_free(spectrum2_);
}

void SlabConvolution::convolve(const double* in, double* out, const double* m) {
  const double t0 = now();
  const std::int64_t nx = s_.global.cells[0], px = s_.global.padded_x();
  const std::int64_t rows = s_.local.cells[1] * s_.local.cells[2];
  double* b = buf_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) b[r * px + i] = in[r * px + i];
  fftw_execute(fwd_);
  fftw_complex* c = reinterpret_cast<fftw_complex*>(buf_);
  const std::int64_t ns = s_.spectral_local;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < ns; ++k) {
    c[k][0] *= m[k];
    c[k][1] *= m[k];
  }
  fftw_execute(bwd_);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) out[r * px + i] = b[r * px + i];
  seconds_ += now() - t0;
}

void SlabConvolution::convolve_pair(const double* in, double* out1, const double* m1, double* out2, const double* m2) {
  const double t0 = now();
  const std::int64_t nx = s_.global.cells[0], px = s_.global.padded_x();
  const std::int64_t rows = s_.local.cells[1] * s_.local.cells[2];
  if (!spectrum2_) {
    spectrum2_ = fftw_alloc_real(std::size_t(nbuf_));
    if (!spectrum2_) throw RuntimeError("out of memory for the distributed FFT buffer");
  }
  double* b = buf_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) b[r * px + i] = in[r * px + i];
  fftw_execute(fwd_);
  fftw_complex* c = reinterpret_cast<fftw_complex*>(buf_);
  fftw_complex* c2 = reinterpret_cast<fftw_complex*>(spectrum2_);
  const std::int64_t ns = s_.spectral_local;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < ns; ++k) {
    c2[k][0] = c[k][0] * m2[k];
    c2[k][1] = c[k][1] * m2[k];
    c[k][0] *= m1[k];
    c[k][1] *= m1[k];
  }
  fftw_execute(bwd_);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) out1[r * px + i] = b[r * px + i];
  std::copy(spectrum2_, spectrum2_ + 2 * ns, buf_);
  fftw_execute(bwd_);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) out2[r * px + i] = b[r * px + i];
  seconds_ += now() - t0;
}

std::vector<double> SlabConvolution::transform_real(const std::function<void(double*)>& sample) { return part(sample, 0); }
std::vector<double> SlabConvolution::transform_imag(const std::function<void(double*)>& sample) { return part(sample, 1); }

std::vector<double> SlabConvolution::part(const std::function<void(double*)>& sample, int which) {
  std::vector<double> a(std::size_t(s_.local.padded_size()), 0.0);
  sample(a.data());
  std::fill(buf_, buf_ + nbuf_, 0.0);
  std::copy(a.begin(), a.end(), buf_);
  fftw_execute(fwd_);
  const fftw_complex* c = reinterpret_cast<const fftw_complex*>(buf_);
  std::vector<double> re(std::size_t(s_.spectral_local));
  for (std::int64_t k = 0; k < s_.spectral_local; ++k) re[std::size_t(k)] = c[k][which];
  return re;
}

void SlabConvolution::forward(const double* in, double* spectrum) {
  const double t0 = now();
  const std::int64_t nx = s_.global.cells[0], px = s_.global.padded_x();
  const std::int64_t rows = s_.local.cells[1] * s_.local.cells[2];
  double* b = buf_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) b[r * px + i] = in[r * px + i];
  fftw_execute(fwd_);
  std::copy(buf_, buf_ + 2 * s_.spectral_local, spectrum);
  seconds_ += now() - t0;
}

void SlabConvolution::backward(double* spectrum, double* out) {
  const double t0 = now();
  const std::int64_t nx = s_.global.cells[0], px = s_.global.padded_x();
  const std::int64_t rows = s_.local.cells[1] * s_.local.cells[2];
  std::copy(spectrum, spectrum + 2 * s_.spectral_local, buf_);
  fftw_execute(bwd_);
  const double* b = buf_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) out[r * px + i] = b[r * px + i];
  seconds_ += now() - t0;
}

engine::Domain build_slab_domain(const SlabLayout& s, const engine::DomainSpec& ds, double delta, int threads) {
  using engine::NodeKind;
  const Grid& g = s.global;
  const Grid& e = s.ext;
  engine::Domain d;
  d.kind.assign(std::size_t(e.padded_size()), NodeKind::gap);
  for (std::int64_t l = 0; l < e.cells[2]; ++l)
    for (std::int64_t j = 0; j < e.cells[1]; ++j) {
      std::int64_t gj = j, gl = l;  // global indices (the slab axis shifted)
      std::int64_t& ga = g.dim == 3 ? gl : gj;
      ga += s.start - s.halo;
      if (ga < 0 || ga >= s.n0) continue;  // beyond the box: never Omega (Omega + delta lies inside the box)
      for (std::int64_t i = 0; i < g.cells[0]; ++i)
        if (engine::in_omega(g, ds, engine::node_point(g, i, gj, gl))) {
          auto n = std::size_t(e.padded_index(i, j, l));
          d.kind[n] = NodeKind::omega;
        }
    }
  const std::int64_t off = s.interior(), nloc = s.local.padded_size();
  if (ds.gamma_complement) {
    for (std::int64_t n = off; n < off + nloc; ++n)
      if (d.kind[std::size_t(n)] != NodeKind::omega) d.kind[std::size_t(n)] = NodeKind::gamma;
  } else {
    // Dilation: number of Omega nodes within delta = (ball * chi), by the distributed FFT; Gamma where >= 1.
    SlabConvolution conv(s, threads, engine::Planner::estimate);
    // The ball |xi| <= delta (1 + 1e-12) at the periodic displacements of the slab's nodes: its real symbol / N.
    auto offset = [&](int a, std::int64_t q) {
      const std::int64_t nq = g.cells[std::size_t(a)];
      return double(q <= nq / 2 ? q : q - nq) * g.spacing[std::size_t(a)];
    };
    std::vector<double> m = conv.transform_real([&](double* b) {
      for (std::int64_t l = 0; l < s.local.cells[2]; ++l)
        for (std::int64_t j = 0; j < s.local.cells[1]; ++j)
          for (std::int64_t i = 0; i < g.cells[0]; ++i) {
            const double x = offset(0, i), y = g.dim > 1 ? offset(1, s.local.first[1] + j) : 0.0,
                         z = g.dim > 2 ? offset(2, s.local.first[2] + l) : 0.0;
            b[s.local.padded_index(i, j, l)] = std::sqrt(x * x + y * y + z * z) > delta * (1 + 1e-12) ? 0.0 : 1.0;
          }
    });
    for (double& v : m) v /= double(g.nodes());
    std::vector<double> mask(std::size_t(nloc), 0.0);
    for (std::int64_t n = 0; n < nloc; ++n) mask[std::size_t(n)] = d.kind[std::size_t(off + n)] == NodeKind::omega ? 1.0 : 0.0;
    conv.convolve(mask.data(), mask.data(), m.data());
    const std::int64_t nx = g.cells[0], px = g.padded_x(), rows = s.local.cells[1] * s.local.cells[2];
    for (std::int64_t r = 0; r < rows; ++r)
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::int64_t n = r * px + i;
        if (d.kind[std::size_t(off + n)] != NodeKind::omega && mask[std::size_t(n)] > 0.5)
          d.kind[std::size_t(off + n)] = NodeKind::gamma;
      }
  }
  const std::int64_t nx = g.cells[0], px = g.padded_x(), rows = s.local.cells[1] * s.local.cells[2];
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) {
      const std::int64_t n = off + r * px + i;
      switch (d.kind[std::size_t(n)]) {
        case NodeKind::omega: d.omega.push_back(n); break;
        case NodeKind::gamma: d.gamma.push_back(n); break;
        case NodeKind::gap: d.gap.push_back(n); break;
      }
    }
  return d;
}

HaloExchange::HaloExchange(const SlabLayout& s, std::vector<std::int64_t> needed) : s_(s) {
  std::sort(needed.begin(), needed.end());
  needed.erase(std::unique(needed.begin(), needed.end()), needed.end());
  std::vector<std::vector<std::int64_t>> ask(std::size_t(s.size));  // per owner: its local interior indices
  std::vector<std::vector<std::int64_t>> fill(std::size_t(s.size));  // matching ext indices here
  for (std::int64_t e : needed) {
    const std::int64_t pe = e / s.plane, within = e % s.plane;
    if (pe >= s.halo && pe < s.halo + s.count) continue;  // our own plane
    const std::int64_t gp = s.start - s.halo + pe;
    const int o = (gp >= 0 && gp < s.n0) ? s.owner(gp) : -1;
    if (o < 0 || o == s.rank)
      throw RuntimeError(fmt::format("MPI halo: plane {} has no other owner (internal error)", gp));
    ask[std::size_t(o)].push_back((gp - s.starts[std::size_t(o)]) * s.plane + within);
    fill[std::size_t(o)].push_back(e);
  }
  std::vector<int> nask(std::size_t(s.size)), ngive(std::size_t(s.size));
  for (int r = 0; r < s.size; ++r) nask[std::size_t(r)] = int(ask[std::size_t(r)].size());
  MPI_Alltoall(nask.data(), 1, MPI_INT, ngive.data(), 1, MPI_INT, s.comm);
  std::vector<int> sdisp(std::size_t(s.size) + 1, 0), rdisp(std::size_t(s.size) + 1, 0);
  for (int r = 0; r < s.size; ++r) {
    sdisp[std::size_t(r) + 1] = sdisp[std::size_t(r)] + nask[std::size_t(r)];
    rdisp[std::size_t(r) + 1] = rdisp[std::size_t(r)] + ngive[std::size_t(r)];
  }
  std::vector<std::int64_t> flat_ask;
  for (int r = 0; r < s.size; ++r) flat_ask.insert(flat_ask.end(), ask[std::size_t(r)].begin(), ask[std::size_t(r)].end());
  std::vector<std::int64_t> flat_give(std::size_t(rdisp.back()));
  MPI_Alltoallv(flat_ask.data(), nask.data(), sdisp.data(), MPI_INT64_T, flat_give.data(), ngive.data(), rdisp.data(),
                MPI_INT64_T, s.comm);
  recv_off_.push_back(0);
  send_off_.push_back(0);
  for (int r = 0; r < s.size; ++r) {
    if (nask[std::size_t(r)] > 0) {
      recv_peers_.push_back(r);
      recv_idx_.insert(recv_idx_.end(), fill[std::size_t(r)].begin(), fill[std::size_t(r)].end());
      recv_off_.push_back(std::int64_t(recv_idx_.size()));
    }
    if (ngive[std::size_t(r)] > 0) {
      send_peers_.push_back(r);
      for (int q = rdisp[std::size_t(r)]; q < rdisp[std::size_t(r) + 1]; ++q)
        send_idx_.push_back(flat_give[std::size_t(q)] + s.interior());
      send_off_.push_back(std::int64_t(send_idx_.size()));
    }
  }
  send_total_ = std::int64_t(send_idx_.size());
  recv_buf_.resize(recv_idx_.size());
  send_buf_.resize(send_idx_.size());
  req_.resize(recv_peers_.size() + send_peers_.size());
}

nlohmann::json HaloExchange::report() const {
  return {{"halo_values_received", values_received()}, {"halo_values_sent", values_sent()}, {"halo_peers", peers()},
          {"halo_seconds", seconds()}, {"halo_exchanges", calls()}};
}

void HaloExchange::exchange(double* u) {
  ++calls_;
  if (recv_peers_.empty() && send_peers_.empty()) return;
  const double t0 = now();
  constexpr int kTag = 4711;
  std::size_t q = 0;
  for (std::size_t p = 0; p < recv_peers_.size(); ++p)
    MPI_Irecv(recv_buf_.data() + recv_off_[p], int(recv_off_[p + 1] - recv_off_[p]), MPI_DOUBLE, recv_peers_[p], kTag,
              s_.comm, &req_[q++]);
  for (std::size_t k = 0; k < send_idx_.size(); ++k) send_buf_[k] = u[send_idx_[k]];
  for (std::size_t p = 0; p < send_peers_.size(); ++p)
    MPI_Isend(send_buf_.data() + send_off_[p], int(send_off_[p + 1] - send_off_[p]), MPI_DOUBLE, send_peers_[p], kTag,
              s_.comm, &req_[q++]);
  MPI_Waitall(int(q), req_.data(), MPI_STATUSES_IGNORE);
  for (std::size_t k = 0; k < recv_idx_.size(); ++k) u[recv_idx_[k]] = recv_buf_[k];
  seconds_ += now() - t0;
}

}  // namespace horizon::mpi
