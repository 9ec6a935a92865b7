// main() of test_mpi: MPI around GoogleTest; the exit code is non-zero when any rank failed.
#include <gtest/gtest.h>

#include <cstdio>

#include "mpi_test_util.hpp"

using cavg_test::world_rank;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  int failed = RUN_ALL_TESTS() != 0 ? 1 : 0;
  int any_failed = 0;
  MPI_Allreduce(&failed, &any_failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (failed && world_rank() != 0)
    std::fprintf(stderr, "rank %d: some test failed on this rank\n", world_rank());
  MPI_Finalize();
  return any_failed;
}
