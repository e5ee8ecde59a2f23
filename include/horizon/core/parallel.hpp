// The process's place in an MPI job (rank, size), MPI start-up and shut-down; one process when MPI is not built.
#pragma once
#include <string>

namespace horizon::parallel {

/// Initialises MPI for the lifetime of the object (MPI_Init_thread, funneled) when the MPI backend is
/// compiled in; otherwise nothing. Create one in main() before anything else.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

/// True when this build contains MPI (HORIZON_ENABLE_MPI).
bool compiled();
/// Rank in MPI_COMM_WORLD and its size; 0 and 1 without MPI or before/after the Session.
int rank();
int size();
inline bool root() { return rank() == 0; }
/// Ends every rank of the job (MPI_Abort) with `code`; plain exit without MPI.
[[noreturn]] void abort(int code);
/// Collective: rank 0 passes its error message ("" = success), every rank gets it back. Throws
/// RuntimeError(message) on every rank when it is not empty. A no-op with one process.
void agree_on_root_status(const std::string& root_error);

}  // namespace horizon::parallel
