// Internal to the suite layer: the checks that keep a suite from mislabelling its results.
#pragma once

#include "cavg/suite/sweep.hpp"

namespace cavg::suite::detail {

/// ConfigError naming the suite file and its key when
/// - a `set`, a scenario's `set`, `sweep.key`, `eval.key` or `eval.set` names a key the runner sets
///   itself (method.name, seed: the suite's `methods` and `seeds` say them);
/// - `eval.key` or an `eval.set` key cannot change an evaluation (train.*, model.*, method.*,
///   sumo.*: the evaluation would be labelled with a value it never used);
/// - `eval.set` names `eval.key`;
/// - two values of `sweep.values` or of `eval.values` are the same value once parsed (8.0, 8.00,
/// 8).
void check_suite_keys(const Suite& s);

}  // namespace cavg::suite::detail
