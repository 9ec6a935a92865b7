// An error as the CLI prints it: one line naming its command once.
#pragma once

#include <cstdio>
#include <cstring>
#include <string>

namespace cavg::cli {

// The message without a leading "cavg <command>: " (the flag parser names the command itself), so
// that the line names it once.
inline const char* unprefixed(const char* what, const std::string& cmd) {
  const std::string prefix = "cavg " + cmd + ": ";
  return std::strncmp(what, prefix.c_str(), prefix.size()) == 0 ? what + prefix.size() : what;
}

// The error as one line: control characters (a newline inside a quoted key, binary data echoed from
// a file) are written as escapes, so that stderr holds exactly one line per error.
inline std::string one_line(const char* what) {
  std::string s;
  for (const char* p = what; *p; ++p) {
    const unsigned char c = static_cast<unsigned char>(*p);
    if (c == '\n') s += "\\n";
    else if (c == '\r') s += "\\r";
    else if (c == '\t') s += "\\t";
    else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      s += buf;
    } else {
      s += static_cast<char>(c);
    }
  }
  return s;
}

/// An error's text for "cavg <cmd>: error: <text>": without its own "cavg <cmd>: " prefix, on one
/// line.
inline std::string error_text(const char* what, const std::string& cmd) {
  return one_line(unprefixed(what, cmd));
}

}  // namespace cavg::cli
