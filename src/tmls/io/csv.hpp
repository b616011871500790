#pragma once
// Streaming CSV reader by column name (SPEC 2): '#' comment lines before the header,
// one header line, columns in any order, extra columns ignored, '.' decimals.
// Every error names file, line and column (InputError). At least 1 M rows/s.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace tmls {

class CsvReader {
 public:
  // `required` columns must be in the header; `optional` ones may be. Column k of
  // the reader is required[k] for k < required.size(), then optional[...].
  CsvReader(const std::filesystem::path& path, std::vector<std::string> required,
            std::vector<std::string> optional = {});
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  // Advances to the next data row (blank lines skipped); false at the end.
  bool next();

  // Is optional column k in the file?
  bool has_column(std::size_t k) const;
  // The field is empty (or the column absent).
  bool is_empty(std::size_t k) const;
  // A finite number; NaN, inf, empty or text throw InputError naming line and column.
  double number(std::size_t k) const;
  // number(k) within [lo, hi]; outside it the InputError names the value, the range
  // and `unit` ("deg", "m").
  double number_in(std::size_t k, double lo, double hi, const char* unit) const;
  // The raw field text, surrounding white space removed.
  std::string_view text(std::size_t k) const;
  // The same without the UTF-8 check (empty when the column is absent): for a field
  // that is only kept, to be read as a number or text later. Valid until next().
  std::string_view raw(std::size_t k) const;

  std::size_t line() const;                      // 1-based line of the current row
  const std::filesystem::path& path() const;
  const std::string& column_name(std::size_t k) const;
  [[noreturn]] void fail(std::size_t k, const std::string& message) const;  // InputError at this row
  [[noreturn]] void fail_row(const std::string& message) const;             // no column

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A field's text (white space removed) as CsvReader::number reads it: a finite
// number, a leading '+' allowed; else `problem` says why (the message number() gives).
double csv_field_number(std::string_view field, std::string* problem);

// SPEC 2: times rise strictly within a file. check() reads column k of the current
// row as a number and throws InputError naming this line and the previous one when
// it is not greater than the previous time.
class RisingTimeCheck {
 public:
  double check(const CsvReader& csv, std::size_t k);

 private:
  bool have_ = false;
  double previous_ = 0.0;
  std::size_t previous_line_ = 0;
};

}  // namespace tmls
