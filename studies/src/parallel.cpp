#include "glint/studies/parallel.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <vector>

#include "glint/optics/error.h"

#ifdef GLINT_HAVE_MPI
// The C API only (OpenMPI and MPICH would otherwise pull in their deprecated C++ bindings).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace glint::studies {

namespace {
[[maybe_unused]] bool g_mpi = false;
int g_rank = 0, g_size = 1;
}  // namespace

bool mpiBuilt() {
#ifdef GLINT_HAVE_MPI
  return true;
#else
  return false;
#endif
}

void parallelInit(int* argc, char*** argv) {
#ifdef GLINT_HAVE_MPI
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMI_SIZE")) return;
  // A block's result (a few kB) above OpenMPI's shared-memory eager limit (4 kB) would wait
  // for rank 0 to post its receive, which it does only between its own blocks: measured, the
  // worker then idles 45 % of the time. 64 kB makes the sends eager (unless the user set it).
  ::setenv("OMPI_MCA_btl_vader_eager_limit", "65536", 0);
  MPI_Init(argc, argv);
  g_mpi = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
#else
  (void)argc, (void)argv;
#endif
}

void parallelFinalize() {
#ifdef GLINT_HAVE_MPI
  if (g_mpi) MPI_Finalize();
  g_mpi = false;
#endif
}

bool isRoot() { return g_rank == 0; }

void broadcast(std::uint64_t& v) {
#ifdef GLINT_HAVE_MPI
  if (g_mpi && g_size > 1) MPI_Bcast(&v, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
#else
  (void)v;
#endif
}
int worldSize() { return g_size; }

void broadcastBytes(std::string& bytes) {
#ifdef GLINT_HAVE_MPI
  if (!g_mpi || g_size == 1) return;
  std::uint64_t n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  bytes.resize(std::size_t(n));
  // In pieces below 2^31 bytes (MPI counts are int).
  for (std::uint64_t off = 0; off < n; off += (1u << 30))
    MPI_Bcast(bytes.data() + off, int(std::min<std::uint64_t>(n - off, 1u << 30)), MPI_BYTE, 0, MPI_COMM_WORLD);
#else
  (void)bytes;
#endif
}

namespace {
void runLocally(std::size_t blocks, const std::function<std::string(std::size_t)>& work,
                const std::function<void(std::size_t, const std::string&)>& consume) {
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::string r = work(b);
    consume(b, r);
  }
}
}  // namespace

#ifdef GLINT_HAVE_MPI
namespace {
constexpr int kTagAssign = 1, kTagResult = 2;
constexpr std::uint64_t kStop = ~std::uint64_t(0);

[[noreturn]] void abortWith(const std::exception& e, bool input) {
  std::cerr << (input ? "error: " : "glint: runtime failure: ") << e.what() << " (rank " << g_rank << ")\n";
  MPI_Abort(MPI_COMM_WORLD, input ? 2 : 1);
  std::abort();
}

std::string guarded(const std::function<std::string(std::size_t)>& work, std::size_t b) {
  try {
    return work(b);
  } catch (const InputError& e) {
    abortWith(e, true);
  } catch (const std::exception& e) {
    abortWith(e, false);
  }
}
}  // namespace
#endif

void distributeBlocks(std::size_t blocks, const std::function<std::string(std::size_t)>& work,
                      const std::function<void(std::size_t, const std::string&)>& consume) {
#ifdef GLINT_HAVE_MPI
  if (!g_mpi || g_size == 1) return runLocally(blocks, work, consume);
  const bool debug = std::getenv("GLINT_DEBUG_MPI") != nullptr;
  if (g_rank != 0) {
    // Worker: blocks until told to stop; each result goes back tagged with its block.
    std::size_t mine = 0;
    double busy = 0;
    const double begin = MPI_Wtime();
    // Results go out with MPI_Isend: a large result waits for rank 0 to receive it (the
    // rendezvous protocol), and the worker must not idle meanwhile.
    std::string sending;
    MPI_Request pending = MPI_REQUEST_NULL;
    for (;;) {
      std::uint64_t b = 0;
      MPI_Recv(&b, 1, MPI_UINT64_T, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (b == kStop) {
        MPI_Wait(&pending, MPI_STATUS_IGNORE);
        if (debug) std::fprintf(stderr, "rank %d: %zu blocks, busy %.3f of %.3f s\n", g_rank, mine, busy, MPI_Wtime() - begin);
        return;
      }
      const double w0 = MPI_Wtime();
      const std::string r = guarded(work, std::size_t(b));
      busy += MPI_Wtime() - w0, ++mine;
      std::string msg(sizeof b, '\0');
      std::memcpy(msg.data(), &b, sizeof b);
      msg += r;
      MPI_Wait(&pending, MPI_STATUS_IGNORE);
      sending = std::move(msg);
      MPI_Isend(sending.data(), int(sending.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD, &pending);
    }
  }
  // Rank 0: hands out blocks, two in flight per worker, works on blocks itself in between,
  // and consumes the results in block order.
  std::size_t next = 0, consumed = 0;
  std::vector<int> outstanding(std::size_t(g_size), 0);
  auto assign = [&](int w) {
    std::uint64_t b = next < blocks ? std::uint64_t(next++) : kStop;
    MPI_Send(&b, 1, MPI_UINT64_T, w, kTagAssign, MPI_COMM_WORLD);
    if (b != kStop) ++outstanding[std::size_t(w)];
  };
  for (int w = 1; w < g_size; ++w) {
    for (int k = 0; k < 3 && next < blocks; ++k) assign(w);
    if (outstanding[std::size_t(w)] == 0) assign(w);  // nothing to do: stop at once
  }
  std::map<std::size_t, std::string> done;
  std::size_t mine0 = 0;
  double busy0 = 0;
  const double begin0 = MPI_Wtime();
  auto receive = [&](bool wait) {
    for (;;) {
      int flag = 0;
      MPI_Status st;
      if (wait) {
        MPI_Probe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &st);
        flag = 1;
        wait = false;
      } else {
        MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &st);
      }
      if (!flag) return;
      int count = 0;
      MPI_Get_count(&st, MPI_BYTE, &count);
      std::string msg(std::size_t(count), '\0');
      MPI_Recv(msg.data(), count, MPI_BYTE, st.MPI_SOURCE, kTagResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      std::uint64_t b = 0;
      std::memcpy(&b, msg.data(), sizeof b);
      done[std::size_t(b)] = msg.substr(sizeof b);
      const int w = st.MPI_SOURCE;
      --outstanding[std::size_t(w)];
      if (next < blocks) assign(w);
      else if (outstanding[std::size_t(w)] == 0) assign(w);  // its last result: stop it
    }
  };
  try {
    while (consumed < blocks) {
      receive(false);
      while (done.count(consumed)) {
        consume(consumed, done[consumed]);
        done.erase(consumed);
        ++consumed;
      }
      if (consumed >= blocks) break;
      if (next < blocks) {
        const std::size_t b = next++;
        const double w0 = MPI_Wtime();
        done[b] = guarded(work, b);
        busy0 += MPI_Wtime() - w0, ++mine0;
      } else {
        receive(true);
      }
    }
  } catch (const InputError& e) {
    abortWith(e, true);
  } catch (const std::exception& e) {
    abortWith(e, false);
  }
  if (debug) std::fprintf(stderr, "rank 0: %zu blocks, busy %.3f of %.3f s\n", mine0, busy0, MPI_Wtime() - begin0);
#else
  runLocally(blocks, work, consume);
#endif
}

}  // namespace glint::studies
