// The one CSV writer and reader of the project (RFC 4180 quoting): a field holding a comma, a
// double quote, CR or LF is written inside double quotes with each quote doubled; every other
// field is written as it is, so files of plain numbers and names keep their bytes.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace cavg {

/// Appends `field` to `line`, quoted when it needs to be.
void append_csv_field(std::string& line, std::string_view field);

/// The cells joined by ',' (each quoted when it needs to be) and a trailing '\n'.
std::string csv_row(const std::vector<std::string>& cells);

/// The rows of CSV text, each split into its cells (quotes removed). Lines end in '\n' or
/// "\r\n"; a final line without one is a row too; an empty line is a row of one empty cell.
/// InputError naming `source` and the line for a quote that is never closed or a stray quote
/// inside an unquoted field.
std::vector<std::vector<std::string>> parse_csv(std::string_view text, const std::string& source);

}  // namespace cavg
