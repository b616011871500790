#include "tmls/io/csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "tmls/core/error.hpp"
#include "tmls/io/input_file.hpp"

namespace tmls {
namespace {

constexpr std::size_t kChunkBytes = 1 << 20;
constexpr std::size_t kMinBufferBytes = 4096;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool is_valid_utf8(std::string_view s);

// A field as it would be quoted in a message: short, non-printable bytes hidden, and
// bytes that are not UTF-8 written as \xNN (a message is UTF-8 text).
std::string quote_field(std::string_view s) {
  const std::string_view head = s.substr(0, 40);
  const bool utf8 = is_valid_utf8(head);
  std::string out;
  for (char c : head) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20) {
      out += '?';
    } else if (u >= 0x80 && !utf8) {
      out += fmt::format("\\x{:02X}", u);
    } else {
      out += c;
    }
  }
  if (s.size() > 40) out += "...";
  return "'" + out + "'";
}

// RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF.
bool is_valid_utf8(std::string_view s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const auto* const end = p + s.size();
  while (p < end) {
    const unsigned c = *p;
    if (c < 0x80) {
      ++p;
      continue;
    }
    std::size_t n = 0;
    unsigned cp = 0;
    if (c >= 0xC2 && c <= 0xDF) n = 1, cp = c & 0x1F;
    else if (c >= 0xE0 && c <= 0xEF) n = 2, cp = c & 0x0F;
    else if (c >= 0xF0 && c <= 0xF4) n = 3, cp = c & 0x07;
    else return false;
    if (static_cast<std::size_t>(end - p) <= n) return false;
    for (std::size_t k = 1; k <= n; ++k) {
      if ((p[k] & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (p[k] & 0x3F);
    }
    if ((n == 2 && cp < 0x800) || (n == 3 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF)) {
      return false;
    }
    p += n + 1;
  }
  return true;
}

}  // namespace

struct CsvReader::Impl {
  std::filesystem::path path;
  std::string file;  // path as text, for messages
  std::FILE* fp = nullptr;
  bool eof = false;

  // Input buffer: [begin, end) not yet consumed.
  std::vector<char> buf;
  std::size_t begin = 0;
  std::size_t end = 0;
  std::size_t line_no = 0;  // line of the last line returned by getline

  std::vector<std::string> names;       // reader columns: required then optional
  std::size_t required_count = 0;
  std::vector<std::string> header;      // the header's fields
  std::vector<int> header_to_column;    // header field -> reader column, -1 = ignored
  std::vector<int> column_to_header;    // reader column -> header field, -1 = absent

  // Current row: trimmed field of each reader column (empty view if absent).
  std::vector<std::string_view> fields;
  std::size_t row_line = 0;

  ~Impl() {
    if (fp) std::fclose(fp);
  }

  // Next line without its end of line; false at the end of the file.
  bool getline(std::string_view& line) {
    for (;;) {
      const char* data = buf.data();
      if (begin < end) {
        const void* nl = std::memchr(data + begin, '\n', end - begin);
        if (nl) {
          const std::size_t stop = static_cast<std::size_t>(static_cast<const char*>(nl) - data);
          line = std::string_view(data + begin, stop - begin);
          begin = stop + 1;
          ++line_no;
          if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
          return true;
        }
      }
      if (eof) {
        if (begin < end) {  // last line without '\n'
          line = std::string_view(data + begin, end - begin);
          begin = end;
          ++line_no;
          if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
          return true;
        }
        return false;
      }
      refill();
    }
  }

  void refill() {
    // Keep the unconsumed tail (a partial line) at the front, grow if a line is huge.
    const std::size_t tail = end - begin;
    if (tail > 0 && begin > 0) std::memmove(buf.data(), buf.data() + begin, tail);
    begin = 0;
    end = tail;
    if (buf.size() - end < buf.size() / 2) buf.resize(2 * buf.size());
    const std::size_t got = std::fread(buf.data() + end, 1, buf.size() - end, fp);
    end += got;
    if (got == 0) {
      if (std::ferror(fp)) {
        throw InputError(file, line_no + 1, "", fmt::format("read error: {}", std::strerror(errno)));
      }
      eof = true;
    }
  }
};

CsvReader::CsvReader(const std::filesystem::path& path, std::vector<std::string> required,
                     std::vector<std::string> optional)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.file = path.string();
  m.required_count = required.size();
  m.names = std::move(required);
  for (auto& name : optional) m.names.push_back(std::move(name));
  m.column_to_header.assign(m.names.size(), -1);
  m.fields.assign(m.names.size(), std::string_view());

  check_input_file(path, "a CSV file");
  m.fp = std::fopen(m.file.c_str(), "rb");
  if (!m.fp) throw InputError(m.file, 0, "", fmt::format("cannot open: {}", std::strerror(errno)));
  // A small file gets a buffer of its own size (the fuzzer reads thousands of them; a
  // megabyte cleared for each was most of its time), a large one reads by the megabyte.
  std::error_code size_error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, size_error);
  m.buf.resize(size_error ? kChunkBytes
                          : static_cast<std::size_t>(std::clamp<std::uintmax_t>(bytes + 1, kMinBufferBytes, kChunkBytes)));

  // Header: the first line that is neither blank nor a '#' comment (SPEC 2).
  std::string_view line;
  for (;;) {
    if (!m.getline(line)) {
      throw InputError(m.file, 0, "",
                       m.line_no == 0 ? "empty file, expected a header line"
                                      : "no header line (only comments or blank lines)");
    }
    if (m.line_no == 1 && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);  // UTF-8 BOM
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    break;
  }
  const std::size_t header_line = m.line_no;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    const std::string_view field =
        trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    m.header.emplace_back(field);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  m.header_to_column.assign(m.header.size(), -1);
  for (std::size_t k = 0; k < m.names.size(); ++k) {
    for (std::size_t h = 0; h < m.header.size(); ++h) {
      if (m.header[h] != m.names[k]) continue;
      if (m.column_to_header[k] >= 0) {
        throw InputError(m.file, header_line, m.names[k], "column named twice in the header");
      }
      m.column_to_header[k] = static_cast<int>(h);
      m.header_to_column[h] = static_cast<int>(k);
    }
  }
  for (std::size_t k = 0; k < m.required_count; ++k) {
    if (m.column_to_header[k] >= 0) continue;
    std::string has;
    for (const auto& h : m.header) has += (has.empty() ? "" : ", ") + h;
    if (has.size() > 300) has = quote_field(has.substr(0, 300)) + " (not a CSV header?)";
    std::string hint;
    if (m.header.size() == 1) {
      for (const char sep : {';', '\t', '|'}) {
        if (line.find(sep) == std::string_view::npos) continue;
        hint = fmt::format("; this file seems to use '{}' between fields, CSV files here are comma separated",
                           sep == '\t' ? std::string("tab") : std::string(1, sep));
        break;
      }
    }
    throw InputError(m.file, header_line, m.names[k],
                     fmt::format("missing required column '{}'; the header has: {}{}", m.names[k], has, hint));
  }
}

CsvReader::~CsvReader() = default;

bool CsvReader::next() {
  Impl& m = *impl_;
  std::string_view line;
  for (;;) {
    if (!m.getline(line)) return false;
    // Blank lines are skipped; '#' comment lines too (SPEC 2 allows them before the
    // header; accepting them anywhere costs nothing).
    std::size_t i = 0;
    while (i < line.size() && is_space(line[i])) ++i;
    if (i == line.size() || line[i] == '#') continue;
    break;
  }
  m.row_line = m.line_no;
  const std::size_t n_header = m.header.size();
  std::size_t h = 0;
  const char* p = line.data();
  const char* const stop = p + line.size();
  for (;;) {
    const char* comma = static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(stop - p)));
    const char* field_end = comma ? comma : stop;
    if (h < n_header) {
      const int k = m.header_to_column[h];
      if (k >= 0) m.fields[static_cast<std::size_t>(k)] = trim(std::string_view(p, static_cast<std::size_t>(field_end - p)));
    }
    ++h;
    if (!comma) break;
    p = comma + 1;
  }
  if (h != n_header) {
    fail_row(fmt::format("{} fields, the header has {}", h, n_header));
  }
  return true;
}

bool CsvReader::has_column(std::size_t k) const {
  return k < impl_->names.size() && impl_->column_to_header[k] >= 0;
}

bool CsvReader::is_empty(std::size_t k) const { return !has_column(k) || impl_->fields[k].empty(); }

double csv_field_number(std::string_view field, std::string* problem) {
  problem->clear();
  if (field.empty()) {
    *problem = "empty value, expected a number";
    return 0.0;
  }
  std::string_view s = field;
  if (s.front() == '+') s.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec == std::errc::result_out_of_range) {
    *problem = fmt::format("{} is out of range for a double", quote_field(field));
  } else if (ec != std::errc() || ptr != s.data() + s.size()) {
    *problem = fmt::format("{} is not a number", quote_field(field));
  } else if (!std::isfinite(value)) {
    *problem = fmt::format("{} is not a finite number", quote_field(field));
  }
  return value;
}

double CsvReader::number(std::size_t k) const {
  if (!has_column(k)) fail(k, "column not in the file");
  std::string problem;
  const double value = csv_field_number(impl_->fields[k], &problem);
  if (!problem.empty()) fail(k, problem);
  return value;
}

double CsvReader::number_in(std::size_t k, double lo, double hi, const char* unit) const {
  const double v = number(k);
  if (!(v >= lo && v <= hi)) fail(k, fmt::format("{} {} is outside [{}, {}] {}", v, unit, lo, hi, unit));
  return v;
}

std::string_view CsvReader::text(std::size_t k) const {
  if (!has_column(k)) return {};
  const std::string_view s = impl_->fields[k];
  if (!is_valid_utf8(s)) fail(k, fmt::format("{} is not UTF-8 text (SPEC 2: CSV files are UTF-8)", quote_field(s)));
  return s;
}

std::string_view CsvReader::raw(std::size_t k) const { return has_column(k) ? std::string_view(impl_->fields[k]) : std::string_view(); }

std::size_t CsvReader::line() const { return impl_->row_line; }
const std::filesystem::path& CsvReader::path() const { return impl_->path; }
const std::string& CsvReader::column_name(std::size_t k) const { return impl_->names.at(k); }

void CsvReader::fail(std::size_t k, const std::string& message) const {
  throw InputError(impl_->file, impl_->row_line, k < impl_->names.size() ? impl_->names[k] : "", message);
}

void CsvReader::fail_row(const std::string& message) const {
  throw InputError(impl_->file, impl_->row_line, "", message);
}

double RisingTimeCheck::check(const CsvReader& csv, std::size_t k) {
  const double t = csv.number(k);
  if (have_ && !(t > previous_)) {
    csv.fail(k, fmt::format("time {} is not after {} at line {} (times must rise strictly)", t, previous_,
                            previous_line_));
  }
  have_ = true;
  previous_ = t;
  previous_line_ = csv.line();
  return t;
}

}  // namespace tmls
