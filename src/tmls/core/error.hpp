#pragma once
// One exception type for bad input (STYLE 6): thrown at the io and CLI edges with
// the file, line and column concerned. The CLI maps it to exit code 2, and
// OutputError (an output path that cannot be written) too.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace tmls {

class InputError : public std::runtime_error {
 public:
  // line 0 = no line (whole file), column "" = no column.
  InputError(std::string file, std::size_t line, std::string column, const std::string& message);
  explicit InputError(const std::string& message);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  std::size_t line_ = 0;
  std::string column_;
  std::string message_;
};

// An output that cannot be written: the path and the reason (read-only, a file in the
// way of a folder, disk full, ...). Not an internal error: the user can fix it.
class OutputError : public std::runtime_error {
 public:
  OutputError(std::string path, const std::string& reason);

  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_;
  std::string reason_;
};

}  // namespace tmls
