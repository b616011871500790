#include "tmls/io/csv.hpp"

#include <gtest/gtest.h>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"

namespace tmls {
namespace {

using test::ScratchDir;
using test::write_text;

TEST(CsvReader, ColumnsByNameAnyOrderWithCommentsAndExtras) {
  ScratchDir dir;
  const auto path = write_text(dir / "a.csv",
                               "# made by hand\n"
                               "  # indented comment\n"
                               "\n"
                               "extra, b ,a,note\r\n"
                               "9,2.5,1e-3,hello\r\n"
                               "\n"
                               "9, +3 ,-4,  world  \n"
                               "9,5,6,last line without newline");
  CsvReader csv(path, {"a", "b"}, {"note", "absent"});
  ASSERT_TRUE(csv.next());
  EXPECT_EQ(csv.line(), 5u);
  EXPECT_DOUBLE_EQ(csv.number(0), 1e-3);
  EXPECT_DOUBLE_EQ(csv.number(1), 2.5);
  EXPECT_EQ(csv.text(2), "hello");
  EXPECT_TRUE(csv.has_column(2));
  EXPECT_FALSE(csv.has_column(3));
  EXPECT_TRUE(csv.is_empty(3));
  ASSERT_TRUE(csv.next());
  EXPECT_EQ(csv.line(), 7u);
  EXPECT_DOUBLE_EQ(csv.number(0), -4.0);
  EXPECT_DOUBLE_EQ(csv.number(1), 3.0);
  EXPECT_EQ(csv.text(2), "world");
  ASSERT_TRUE(csv.next());
  EXPECT_EQ(csv.text(2), "last line without newline");
  EXPECT_FALSE(csv.next());
  EXPECT_FALSE(csv.next());
}

// raw(): the field as text() gives it, trimmed, but without the UTF-8 check; empty
// for an absent column.
TEST(CsvReader, RawFieldIsTheTrimmedTextUnchecked) {
  ScratchDir dir;
  const auto path = write_text(dir / "raw.csv", "a,b\n  1.5 ,x\xff\n");
  CsvReader csv(path, {"a", "b"}, {"absent"});
  ASSERT_TRUE(csv.next());
  EXPECT_EQ(csv.raw(0), "1.5");
  EXPECT_EQ(csv.raw(0), csv.text(0));
  EXPECT_EQ(csv.raw(1), "x\xff");
  EXPECT_THROW(csv.text(1), InputError);
  EXPECT_EQ(csv.raw(2), "");
}

TEST(CsvReader, ManyRowsAcrossBufferRefills) {
  ScratchDir dir;
  std::string text = "i,x\n";
  const int n = 200000;  // ~3 MB: several 1 MiB refills, lines split across them
  for (int i = 0; i < n; ++i) text += std::to_string(i) + "," + std::to_string(i * 0.25) + "\n";
  const auto path = write_text(dir / "big.csv", text);
  CsvReader csv(path, {"x", "i"});
  int rows = 0;
  while (csv.next()) {
    ASSERT_EQ(csv.number(1), rows);
    ASSERT_EQ(csv.number(0), rows * 0.25);
    ASSERT_EQ(csv.line(), static_cast<std::size_t>(rows + 2));
    ++rows;
  }
  EXPECT_EQ(rows, n);
}

TEST(CsvReader, MissingFile) {
  ScratchDir dir;
  EXPECT_INPUT_ERROR(CsvReader(dir / "nope.csv", {"a"}), "nope.csv", "not found");
}

TEST(CsvReader, EmptyFile) {
  ScratchDir dir;
  EXPECT_INPUT_ERROR(CsvReader(write_text(dir / "e.csv", ""), {"a"}), "e.csv", "empty file");
  EXPECT_INPUT_ERROR(CsvReader(write_text(dir / "c.csv", "# only a comment\n\n"), {"a"}), "c.csv", "no header");
}

TEST(CsvReader, MissingRequiredColumnNamesItAndListsTheHeader) {
  ScratchDir dir;
  const auto path = write_text(dir / "m.csv", "# c\ntime_s,heading_deg\n1,2\n");
  try {
    CsvReader csv(path, {"time_s", "pitch_deg"});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.column(), "pitch_deg");
    EXPECT_NE(std::string(e.what()).find("m.csv:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("missing required column 'pitch_deg'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the header has: time_s, heading_deg"), std::string::npos) << e.what();
  }
}

TEST(CsvReader, NonNumericNanInfAndEmptyNameLineAndColumn) {
  ScratchDir dir;
  const auto path = write_text(dir / "n.csv", "a,b\n1,2\n1,abc\n1,nan\n1,-inf\n1,\n1,2x\n1,1e999\n");
  CsvReader csv(path, {"a", "b"});
  ASSERT_TRUE(csv.next());
  EXPECT_EQ(csv.number(1), 2.0);
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.number(1), "n.csv:3", "column 'b'", "'abc' is not a number");
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.number(1), "n.csv:4", "column 'b'", "not a finite number");
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.number(1), "n.csv:5", "column 'b'", "not a finite number");
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.number(1), "n.csv:6", "column 'b'", "empty value");
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.number(1), "n.csv:7", "'2x' is not a number");
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.number(1), "n.csv:8", "out of range");
}

TEST(CsvReader, RowWithWrongFieldCount) {
  ScratchDir dir;
  const auto path = write_text(dir / "f.csv", "a,b,c\n1,2,3\n1,2\n");
  CsvReader csv(path, {"a"});
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(csv.next(), "f.csv:3", "2 fields, the header has 3");
}

TEST(CsvReader, ColumnNamedTwice) {
  ScratchDir dir;
  EXPECT_INPUT_ERROR(CsvReader(write_text(dir / "d.csv", "a,b,a\n"), {"a"}), "d.csv:1", "named twice");
}

TEST(RisingTimeCheck, NamesBothLines) {
  ScratchDir dir;
  const auto path = write_text(dir / "t.csv", "time_s\n0.1\n# note\n0.2\n0.2\n");
  CsvReader csv(path, {"time_s"});
  RisingTimeCheck rising;
  ASSERT_TRUE(csv.next());
  rising.check(csv, 0);
  ASSERT_TRUE(csv.next());
  rising.check(csv, 0);
  ASSERT_TRUE(csv.next());
  EXPECT_INPUT_ERROR(rising.check(csv, 0), "t.csv:5", "column 'time_s'", "not after 0.2 at line 4");
}

}  // namespace
}  // namespace tmls
