// The checkpoint codec of a training algorithm's state (cavg/nn/state_codec.hpp).
#include "cavg/nn/state_codec.hpp"

#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "cavg/common/error.hpp"
#include "cavg/nn/checkpoint.hpp"

namespace cavg::nn {

namespace {

std::string tagged(const std::string& key, int rank) {
  return rank == 0 ? key : key + "." + std::to_string(rank);
}

void append_fields(std::string& out, const std::vector<StateField>& fields, int rank) {
  for (const StateField& f : fields) {
    const std::string key = tagged(f.key, rank);
    if (f.sized)
      out += key + " " + std::to_string(f.value.size()) + "\n" + f.value;
    else
      out += key + " " + f.value + "\n";
  }
}

/// Reads the lines and sized blocks of a blob; errors name the file and what is wrong.
class BlobReader {
 public:
  BlobReader(const std::string& blob, std::string file, std::string kind)
      : blob_(blob), file_(std::move(file)), kind_(std::move(kind)) {}

  InputError fail(const std::string& why) const {
    return InputError(file_ + ": not " + kind_ + " training checkpoint (" + why + ")");
  }
  bool at_end() const { return pos_ == blob_.size(); }
  /// The next line when it starts with `prefix` (consumed), else nullopt (nothing consumed).
  std::optional<std::string> optional_field(const std::string& prefix) {
    const std::size_t nl = blob_.find('\n', pos_);
    if (nl == std::string::npos || blob_.compare(pos_, prefix.size(), prefix) != 0)
      return std::nullopt;
    std::string v = blob_.substr(pos_ + prefix.size(), nl - pos_ - prefix.size());
    pos_ = nl + 1;
    return v;
  }
  std::string line() {
    const std::size_t nl = blob_.find('\n', pos_);
    if (nl == std::string::npos) throw fail("truncated state");
    std::string l = blob_.substr(pos_, nl - pos_);
    pos_ = nl + 1;
    return l;
  }
  std::string field(const std::string& key) {
    const std::string l = line();
    const std::string prefix = key + " ";
    if (l.compare(0, prefix.size(), prefix) != 0) throw fail("missing " + key);
    return l.substr(prefix.size());
  }
  std::vector<StateField> fields(const std::vector<StateField>& schema, int rank) {
    std::vector<StateField> out;
    for (const StateField& f : schema) {
      const std::string key = tagged(f.key, rank);
      std::string value = field(key);
      if (f.sized) {
        std::size_t n = 0;
        try {
          n = std::stoull(value);
        } catch (const std::logic_error&) {
          throw fail("bad " + key + " size");
        }
        if (blob_.size() - pos_ < n) throw fail(key + " size mismatch");
        value = blob_.substr(pos_, n);
        pos_ += n;
      }
      out.push_back(StateField{f.key, std::move(value), f.sized});
    }
    return out;
  }

 private:
  const std::string& blob_;
  std::string file_, kind_;
  std::size_t pos_ = 0;
};

// The bundle of several named stores (see the header): parameters, then the optimisers' moments.
void build_bundle(ParamStore& bundle, const std::vector<StateTensors>& tensors, bool copy_values) {
  for (const StateTensors& t : tensors) {
    for (std::size_t i = 0; i < t.params->size(); ++i) {
      const Param& p = t.params->at(i);
      Param& q = bundle.add(t.name + "/" + p.name, static_cast<int>(p.value.rows()),
                            static_cast<int>(p.value.cols()));
      if (copy_values) q.value = p.value;
    }
  }
  for (const StateTensors& t : tensors) {
    if (t.adam == nullptr) continue;
    for (std::size_t i = 0; i < t.params->size(); ++i) {
      const Param& p = t.params->at(i);
      const int r = static_cast<int>(p.value.rows()), c = static_cast<int>(p.value.cols());
      Param& m = bundle.add("adam_" + t.name + ".m/" + p.name, r, c);
      Param& v = bundle.add("adam_" + t.name + ".v/" + p.name, r, c);
      if (copy_values) {
        m.value = t.adam->first_moments()[i];
        v.value = t.adam->second_moments()[i];
      }
    }
  }
}

// Distributes a loaded bundle (validated) into the stores and optimisers.
void take_bundle(const ParamStore& bundle, const std::vector<StateTensors>& tensors,
                 const std::vector<long long>& steps) {
  std::size_t k = 0;
  for (const StateTensors& t : tensors)
    for (std::size_t i = 0; i < t.params->size(); ++i) t.params->at(i).value = bundle.at(k++).value;
  std::size_t a = 0;
  for (const StateTensors& t : tensors) {
    if (t.adam == nullptr) continue;
    std::vector<Mat> m, v;
    for (std::size_t i = 0; i < t.params->size(); ++i) {
      m.push_back(bundle.at(k++).value);
      v.push_back(bundle.at(k++).value);
    }
    t.adam->set_state(steps[a++], std::move(m), std::move(v));
  }
}

bool single_store(const std::vector<StateTensors>& tensors) {
  return tensors.size() == 1 && tensors[0].name.empty();
}

}  // namespace

std::string encode_state_blob(const std::string& magic, const StateBlob& s) {
  std::string out = magic + "\n";
  if (!s.run_id.empty()) out += "run_id " + s.run_id + "\nconfig_hash " + s.config_hash + "\n";
  append_fields(out, s.head, 0);
  append_fields(out, s.workers[0], 0);
  if (s.ranks > 1) {
    out += "ranks " + std::to_string(s.ranks) + "\n";
    append_fields(out, s.group, 0);
    for (int r = 1; r < s.ranks; ++r) append_fields(out, s.workers[r], r);
  }
  return out;
}

StateBlob decode_state_blob(const StateSchema& schema, const std::string& blob,
                            const std::string& file) {
  BlobReader in(blob, file, schema.kind);
  if (in.line() != schema.magic) throw in.fail("bad state header");
  StateBlob s;
  s.run_id = in.optional_field("run_id ").value_or("");
  s.config_hash = in.optional_field("config_hash ").value_or("");
  s.head = in.fields(schema.head, 0);
  s.workers.push_back(in.fields(schema.worker, 0));
  if (!in.at_end()) {  // a data-parallel run's group fields and workers 1..K-1
    try {
      s.ranks = std::stoi(in.field("ranks"));
    } catch (const std::logic_error&) {
      throw in.fail("bad ranks");
    }
    if (s.ranks < 2) throw in.fail("bad ranks");
    s.group = in.fields(schema.group, 0);
    for (int r = 1; r < s.ranks; ++r) s.workers.push_back(in.fields(schema.worker, r));
    if (!in.at_end()) throw in.fail("trailing bytes");
  }
  return s;
}

std::string pack_state_fields(const std::vector<StateField>& fields) {
  std::string out;
  append_fields(out, fields, 0);
  return out;
}

std::vector<StateField> unpack_state_fields(const std::vector<StateField>& schema,
                                            const std::string& text, const std::string& kind,
                                            const std::string& file) {
  BlobReader in(text, file, kind);
  return in.fields(schema, 0);
}

void save_state_checkpoint(const std::string& file, const std::vector<StateTensors>& tensors,
                           const std::string& architecture, const std::string& blob) {
  if (single_store(tensors)) {
    save_checkpoint(file, *tensors[0].params, tensors[0].adam, architecture, blob);
    return;
  }
  ParamStore bundle;
  build_bundle(bundle, tensors, true);
  std::string steps = "adam_steps";
  for (const StateTensors& t : tensors)
    if (t.adam != nullptr) steps += " " + std::to_string(t.adam->step_count());
  save_checkpoint(file, bundle, nullptr, architecture, steps + "\n" + blob);
}

std::string load_state_checkpoint(const std::string& file, const std::vector<StateTensors>& tensors,
                                  const std::string& architecture, const std::string& kind) {
  if (single_store(tensors))
    return load_checkpoint(file, *tensors[0].params, tensors[0].adam, architecture);
  ParamStore bundle;
  build_bundle(bundle, tensors, false);
  const std::string full = load_checkpoint(file, bundle, nullptr, architecture);
  const std::size_t nl = full.find('\n');
  std::vector<long long> steps;
  {
    std::istringstream is(nl == std::string::npos ? std::string() : full.substr(0, nl));
    std::string key;
    is >> key;
    bool ok = !is.fail() && key == "adam_steps";
    for (const StateTensors& t : tensors) {
      if (t.adam == nullptr) continue;
      long long s = -1;
      is >> s;
      ok = ok && !is.fail() && s >= 0;
      steps.push_back(s);
    }
    if (!ok) throw InputError(file + ": not " + kind + " checkpoint (no optimiser step counts)");
  }
  take_bundle(bundle, tensors, steps);  // validated: now distribute the values
  return full.substr(nl + 1);
}

}  // namespace cavg::nn
