// MPI start-up/shut-down and rank queries (no-ops without HORIZON_WITH_MPI).
#include "horizon/core/parallel.hpp"

#include <cstdlib>
#include <vector>

#include "horizon/core/errors.hpp"

#ifdef HORIZON_WITH_MPI
#include <mpi.h>
#endif

namespace horizon::parallel {

#ifdef HORIZON_WITH_MPI
namespace {
bool active() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}
}  // namespace

Session::Session(int* argc, char*** argv) {
  if (active()) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
}
Session::~Session() {
  if (active()) MPI_Finalize();
}
bool compiled() { return true; }
int rank() {
  if (!active()) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int size() {
  if (!active()) return 1;
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}
void abort(int code) {
  if (active()) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}
void agree_on_root_status(const std::string& root_error) {
  if (size() == 1) {
    if (!root_error.empty()) throw RuntimeError(root_error);
    return;
  }
  long long n = root() ? (long long)root_error.size() : 0;
  MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  std::string msg = root() ? root_error : std::string(std::size_t(n), '\0');
  if (n > 0) MPI_Bcast(msg.data(), int(n), MPI_CHAR, 0, MPI_COMM_WORLD);
  if (!msg.empty()) throw RuntimeError(msg);
}
#else
Session::Session(int*, char***) {}
Session::~Session() = default;
bool compiled() { return false; }
int rank() { return 0; }
int size() { return 1; }
void abort(int code) { std::exit(code); }
void agree_on_root_status(const std::string& root_error) {
  if (!root_error.empty()) throw RuntimeError(root_error);
}
#endif

}  // namespace horizon::parallel
