#pragma once
// Sweeps over many machines: blocks of positions handed out by rank 0 to the MPI
// ranks on request (dynamic load balancing: a hand is not uniform work), the results
// gathered on rank 0 in block order. Without MPI, or with one rank, the blocks run here in
// order. Each block's result is a pure function of the block, so the output is the same
// bytes for any number of ranks.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace glint::studies {

// MPI set-up: initialised only when glint runs under mpirun (OMPI_COMM_WORLD_SIZE or
// PMI_SIZE in the environment) and glint was built with MPI.
void parallelInit(int* argc, char*** argv);
void parallelFinalize();
bool isRoot();          // rank 0, or no MPI
int worldSize();        // 1 without MPI
bool mpiBuilt();

// Rank 0's value of v on every rank (a no-op without MPI).
void broadcast(std::uint64_t& v);
void broadcastBytes(std::string& bytes);

// Runs work(b) for b in 0 .. blocks-1 across the ranks; on rank 0 calls consume(b, bytes) in
// block order. Rank 0 works on blocks too, between serving the others (three blocks in
// flight per worker). An exception in any rank aborts the run with exit code 1 (2 for
// InputError) after printing it with the rank to stderr: the one place where studies/ prints,
// since MPI_Abort ends every rank before an error could travel back to the command line.
void distributeBlocks(std::size_t blocks, const std::function<std::string(std::size_t)>& work,
                      const std::function<void(std::size_t, const std::string&)>& consume);

}  // namespace glint::studies
