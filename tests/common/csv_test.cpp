// The CSV writer and reader of cavg/common/csv.hpp: plain fields keep their bytes, fields that
// need quoting are quoted, and the reader reads back what the writer wrote.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"

using cavg::csv_row;
using cavg::parse_csv;

TEST(Csv, PlainFieldsAreWrittenAsTheyAre) {
  EXPECT_EQ(csv_row({"update", "1", "-0.5", "1e-05", ""}), "update,1,-0.5,1e-05,\n");
  std::string line = "x,";
  cavg::append_csv_field(line, "veh.3");
  EXPECT_EQ(line, "x,veh.3");
}

TEST(Csv, FieldsWithSeparatorsOrQuotesAreQuoted) {
  EXPECT_EQ(csv_row({"a,b", "say \"hi\"", "two\nlines", "cr\r"}),
            "\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",\"cr\r\"\n");
}

TEST(Csv, ReaderReadsBackWhatTheWriterWrote) {
  const std::vector<std::vector<std::string>> rows = {
      {"id", "edge", "note"}, {"flow.0", "e,1", "a \"quoted\" word"}, {"", "x\ny", ""}};
  std::string text;
  for (const auto& r : rows) text += csv_row(r);
  EXPECT_EQ(parse_csv(text, "t.csv"), rows);
}

TEST(Csv, ReaderTakesCrLfAndAFinalLineWithoutNewline) {
  const auto rows = parse_csv("a,b\r\n1,2\r\n3,\"4\"", "t.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1], (std::vector<std::string>{"1", "2"}));
  EXPECT_EQ(rows[2], (std::vector<std::string>{"3", "4"}));
  EXPECT_EQ(parse_csv("", "t.csv").size(), 0u);
  EXPECT_EQ(parse_csv("\n", "t.csv"), (std::vector<std::vector<std::string>>{{""}}));
}

TEST(Csv, MalformedQuotingNamesTheSourceAndLine) {
  auto message = [](const std::string& text) {
    try {
      parse_csv(text, "runs/index.csv");
    } catch (const cavg::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("a,b\n1,\"open\n2,3\n").find("runs/index.csv:2: malformed CSV: a quote that "
                                                 "is never closed"),
            std::string::npos);
  EXPECT_NE(message("a\nx\"y\n").find("runs/index.csv:2: malformed CSV: a quote inside an "
                                      "unquoted field"),
            std::string::npos);
  EXPECT_NE(message("\"a\"b\n").find("runs/index.csv:1: malformed CSV: text after a closing "
                                     "quote"),
            std::string::npos);
}
