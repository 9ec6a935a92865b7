#include "cavg/common/csv.hpp"

#include "cavg/common/error.hpp"

namespace cavg {

void append_csv_field(std::string& line, std::string_view field) {
  if (field.find_first_of(",\"\r\n") == std::string_view::npos) {
    line.append(field);
    return;
  }
  line += '"';
  for (char c : field) {
    if (c == '"') line += '"';
    line += c;
  }
  line += '"';
}

std::string csv_row(const std::vector<std::string>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) line += ',';
    append_csv_field(line, cells[i]);
  }
  return line + '\n';
}

std::vector<std::vector<std::string>> parse_csv(std::string_view text, const std::string& source) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string cell;
  int line = 1, quote_line = 0;
  bool quoted = false;       // inside a quoted field
  bool was_quoted = false;   // the current field was quoted (only a separator may follow)
  auto fail = [&](int at, const char* why) {
    return InputError(source + ":" + std::to_string(at) + ": malformed CSV: " + why);
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
        was_quoted = true;
      } else {
        if (c == '\n') ++line;
        cell += c;
      }
    } else if (c == ',' || c == '\n' || (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
      row.push_back(std::move(cell));
      cell.clear();
      was_quoted = false;
      if (c != ',') {
        if (c == '\r') ++i;
        rows.push_back(std::move(row));
        row.clear();
        ++line;
      }
    } else if (was_quoted) {
      throw fail(line, "text after a closing quote");
    } else if (c == '"') {
      if (!cell.empty()) throw fail(line, "a quote inside an unquoted field");
      quoted = true;
      quote_line = line;
    } else {
      cell += c;
    }
  }
  if (quoted) throw fail(quote_line, "a quote that is never closed");
  if (!cell.empty() || !row.empty() || was_quoted) {
    row.push_back(std::move(cell));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace cavg
