// The checkpoint codec of a training algorithm's state: its named tensors (parameter stores, each
// with its Adam optimiser or none) in one nn checkpoint (cavg/nn/checkpoint.hpp), and a text blob
// of named fields (counters, RNG states, byte blocks such as a replay buffer) for every worker of
// a run. The training loop (rl) writes and reads every checkpoint through it.
//
// Tensors. One store without a name: the checkpoint's own parameters and Adam section. Several
// named stores (e.g. actor, critic, target_actor, target_critic): one bundle of parameters
// "<name>/<param>" in order, then the moments "adam_<name>.m/<param>", "adam_<name>.v/<param>" of
// each store with an optimiser, and the blob starts with "adam_steps S1 S2 ...\n" (their step
// counts, in order).
//
// Blob (text lines, then sized byte blocks):
//   <magic>\n [run_id R\nconfig_hash H\n] head fields, worker 0's fields
//   and, for K > 1 workers: ranks K\n  the group fields  worker r's fields tagged ".r", r = 1..K-1
// A field is "key value\n" or, when sized, "key N\n" followed by N bytes.
#pragma once

#include <string>
#include <vector>

#include "cavg/nn/adam.hpp"
#include "cavg/nn/param_store.hpp"

namespace cavg::nn {

/// One named entry of the blob.
struct StateField {
  std::string key;
  std::string value;
  bool sized = false;  ///< "key N\n" + N bytes (binary) rather than "key value\n"
};

/// One parameter store of the state and its optimiser (nullptr: none).
struct StateTensors {
  std::string name;  ///< "" only for a state of a single store
  ParamStore* params = nullptr;
  Adam* adam = nullptr;
};

/// What a blob must hold: its first line, what errors call it ("not <kind> training checkpoint
/// (...)", e.g. "a PPO"), and the keys of the head, of each worker and of the group (values
/// unused; `sized` says how each is stored).
struct StateSchema {
  std::string magic, kind;
  std::vector<StateField> head, worker, group;
};

/// A blob's content.
struct StateBlob {
  std::string run_id, config_hash;  ///< the run identity lines ("" = none)
  std::vector<StateField> head;
  int ranks = 1;
  std::vector<StateField> group;                 ///< only when ranks > 1
  std::vector<std::vector<StateField>> workers;  ///< worker 0 first, `ranks` of them
};

std::string encode_state_blob(const std::string& magic, const StateBlob& blob);
/// InputError naming `file` ("not <kind> training checkpoint (why)") on a bad header, a missing
/// or malformed field, a bad size, a bad rank count or trailing bytes.
StateBlob decode_state_blob(const StateSchema& schema, const std::string& blob,
                            const std::string& file);

/// Fields as one text (to move them between workers) and back (InputError as above).
std::string pack_state_fields(const std::vector<StateField>& fields);
std::vector<StateField> unpack_state_fields(const std::vector<StateField>& schema,
                                            const std::string& text, const std::string& kind,
                                            const std::string& file);

/// Writes `tensors` and `blob` to `file` (atomic; RuntimeError on I/O failure).
void save_state_checkpoint(const std::string& file, const std::vector<StateTensors>& tensors,
                           const std::string& architecture, const std::string& blob);
/// Loads a save_state_checkpoint() file into `tensors` and returns its blob. InputError naming the
/// file when it is missing, corrupt or of another architecture, or (several stores) lacks the
/// optimiser step counts ("not <kind> checkpoint (no optimiser step counts)"); nothing is
/// modified then.
std::string load_state_checkpoint(const std::string& file, const std::vector<StateTensors>& tensors,
                                  const std::string& architecture, const std::string& kind);

}  // namespace cavg::nn
