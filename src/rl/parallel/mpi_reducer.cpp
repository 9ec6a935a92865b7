// MpiReducer: the MPI collectives of data-parallel training (compiled only with MPI).
#include "cavg/rl/parallel/mpi_reducer.hpp"

#ifdef CAVG_HAVE_MPI

#include <algorithm>
#include <stdexcept>

namespace cavg::rl {

namespace {
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI error in ") + what);
}
}  // namespace

MpiReducer::MpiReducer(MPI_Comm comm) : comm_(comm) {
  check(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(comm_, &size_), "MPI_Comm_size");
}

void MpiReducer::sum(std::vector<double>& values) {
  if (size_ == 1) return;
  const int n = static_cast<int>(values.size());
  if (rank_ == 0) gathered_.resize(static_cast<std::size_t>(n) * size_);
  check(MPI_Gather(values.data(), n, MPI_DOUBLE, rank_ == 0 ? gathered_.data() : nullptr, n,
                   MPI_DOUBLE, 0, comm_),
        "MPI_Gather");
  if (rank_ == 0) {
    // Rank order: ((v0 + v1) + v2) + ...
    for (int i = 0; i < n; ++i) {
      double s = gathered_[i];
      for (int r = 1; r < size_; ++r) s += gathered_[static_cast<std::size_t>(r) * n + i];
      values[i] = s;
    }
  }
  check(MPI_Bcast(values.data(), n, MPI_DOUBLE, 0, comm_), "MPI_Bcast");
}

void MpiReducer::broadcast(std::string& bytes) {
  if (size_ == 1) return;
  long long n = static_cast<long long>(bytes.size());
  check(MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, comm_), "MPI_Bcast");
  bytes.resize(static_cast<std::size_t>(n));
  check(MPI_Bcast(bytes.data(), static_cast<int>(n), MPI_BYTE, 0, comm_), "MPI_Bcast");
}

std::vector<std::string> MpiReducer::all_gather(const std::string& bytes) {
  if (size_ == 1) return {bytes};
  const int n = static_cast<int>(bytes.size());
  std::vector<int> sizes(size_), offsets(size_);
  check(MPI_Allgather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, comm_), "MPI_Allgather");
  int total = 0;
  for (int r = 0; r < size_; ++r) {
    offsets[r] = total;
    total += sizes[r];
  }
  std::string all(static_cast<std::size_t>(total), '\0');
  check(MPI_Allgatherv(bytes.data(), n, MPI_BYTE, all.data(), sizes.data(), offsets.data(),
                       MPI_BYTE, comm_),
        "MPI_Allgatherv");
  std::vector<std::string> out;
  out.reserve(size_);
  for (int r = 0; r < size_; ++r) out.push_back(all.substr(offsets[r], sizes[r]));
  return out;
}

namespace {
// Point-to-point transfer of one byte string of any size, in pieces MPI's int counts can hold.
constexpr long long kPiece = 1LL << 30;

void send_bytes(const std::string& bytes, int dest, MPI_Comm comm) {
  long long n = static_cast<long long>(bytes.size());
  check(MPI_Send(&n, 1, MPI_LONG_LONG, dest, 0, comm), "MPI_Send");
  for (long long off = 0; off < n; off += kPiece) {
    const int len = static_cast<int>(std::min(kPiece, n - off));
    check(MPI_Send(bytes.data() + off, len, MPI_BYTE, dest, 1, comm), "MPI_Send");
  }
}

std::string recv_bytes(int source, MPI_Comm comm) {
  long long n = 0;
  check(MPI_Recv(&n, 1, MPI_LONG_LONG, source, 0, comm, MPI_STATUS_IGNORE), "MPI_Recv");
  std::string bytes(static_cast<std::size_t>(n), '\0');
  for (long long off = 0; off < n; off += kPiece) {
    const int len = static_cast<int>(std::min(kPiece, n - off));
    check(MPI_Recv(bytes.data() + off, len, MPI_BYTE, source, 1, comm, MPI_STATUS_IGNORE),
          "MPI_Recv");
  }
  return bytes;
}
}  // namespace

std::vector<std::string> MpiReducer::gather(const std::string& bytes) {
  if (size_ == 1) return {bytes};
  if (rank_ != 0) {
    send_bytes(bytes, 0, comm_);
    return {};
  }
  std::vector<std::string> out;
  out.reserve(size_);
  out.push_back(bytes);
  for (int r = 1; r < size_; ++r) out.push_back(recv_bytes(r, comm_));
  return out;
}

std::string MpiReducer::scatter(const std::vector<std::string>& parts) {
  if (size_ == 1) return parts.empty() ? std::string() : parts[0];
  if (rank_ != 0) return recv_bytes(0, comm_);
  if (static_cast<int>(parts.size()) != size_)
    throw std::invalid_argument("MpiReducer::scatter: one part per rank expected");
  for (int r = 1; r < size_; ++r) send_bytes(parts[r], r, comm_);
  return parts[0];
}

}  // namespace cavg::rl

#endif  // CAVG_HAVE_MPI
