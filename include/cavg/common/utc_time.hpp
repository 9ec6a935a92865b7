// The current time in UTC as text (resume.log's timestamps, a SLURM submission's folder name).
#pragma once

#include <string>

namespace cavg {

/// Now, in UTC, formatted by strftime with `format` (at most 63 characters of output).
std::string utc_now(const char* format);

}  // namespace cavg
