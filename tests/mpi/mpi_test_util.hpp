// Helpers shared by the data-parallel tests (run under mpirun -np 2).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cavg/nn/param_store.hpp"
#include "cavg/rl/parallel/mpi_reducer.hpp"  // mpi.h (C API)

namespace cavg_test {

inline int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

/// A directory name shared by the ranks of MPI_COMM_WORLD (rank 0's pid), created fresh by
/// rank 0; '/' in `tag` (parameterised test names) becomes '_'.
inline std::string shared_dir(std::string tag) {
  for (char& c : tag) c = (c == '/') ? '_' : c;
  long long pid = ::getpid();
  MPI_Bcast(&pid, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  const std::string d = (std::filesystem::temp_directory_path() /
                         ("cavg_mpi_" + tag + "_" + std::to_string(pid)))
                            .string();
  if (world_rank() == 0) std::filesystem::remove_all(d);
  MPI_Barrier(MPI_COMM_WORLD);
  return d;
}

/// Every parameter value's bytes, in store order.
inline std::string param_bytes(const cavg::nn::ParamStore& p) {
  std::string out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& v = p.at(i).value;
    out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
  }
  return out;
}

/// A whole file's text ("" when it cannot be read).
inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace cavg_test
