#include "cavg/common/run_layout.hpp"

#include "cavg/common/files.hpp"

namespace cavg {

std::string RunLayout::path(const char* name) const { return path_join(dir_, name); }

}  // namespace cavg
