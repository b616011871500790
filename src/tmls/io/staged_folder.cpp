#include "tmls/io/staged_folder.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "tmls/core/error.hpp"

namespace tmls {
namespace fs = std::filesystem;
namespace {

constexpr const char* kStaging = ".staging-";
constexpr const char* kOld = ".old-";

fs::path normal_absolute(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) a = fs::absolute(p, ec).lexically_normal();
  // "out/" and "out" are the same folder: no empty last component.
  if (!a.empty() && a.filename().empty()) a = a.parent_path();
  return a;
}

// `inner` equals `outer` or lies inside it (both normalised absolute paths).
bool is_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

// The pid in ".<name><tag><pid>", or 0 when `entry` is not such a name.
pid_t pid_in_name(const std::string& entry, const std::string& prefix) {
  if (!entry.starts_with(prefix)) return 0;
  const char* begin = entry.data() + prefix.size();
  const char* end = entry.data() + entry.size();
  long pid = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, pid);
  return (ec == std::errc() && ptr == end && pid > 0) ? static_cast<pid_t>(pid) : 0;
}

bool process_alive(pid_t pid) { return ::kill(pid, 0) == 0 || errno == EPERM; }

// What a run killed with kill -9 left beside `final_dir`: its staging folder (removed),
// or, if it died inside the fallback two-rename swap, the previous output moved aside
// (put back when the destination is missing, else removed).
void clean_up_after_killed_runs(const fs::path& final_dir) {
  const std::string name = final_dir.filename().string();
  const std::string staging_prefix = "." + name + kStaging;
  const std::string old_prefix = "." + name + kOld;
  std::error_code ec;
  for (fs::directory_iterator it(final_dir.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string entry = it->path().filename().string();
    pid_t pid = pid_in_name(entry, staging_prefix);
    const bool old = pid == 0;
    if (old) pid = pid_in_name(entry, old_prefix);
    if (pid == 0 || pid == ::getpid() || process_alive(pid)) continue;
    std::error_code ignore;
    if (old && !fs::exists(final_dir, ignore)) {
      fs::rename(it->path(), final_dir, ignore);
    } else {
      fs::remove_all(it->path(), ignore);
    }
  }
}

}  // namespace

StagedFolder::StagedFolder(const fs::path& final_dir, const fs::path& marker) : final_(normal_absolute(final_dir)) {
  std::error_code ec;
  const fs::path parent = final_.parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw OutputError(parent.string(), ec.message());
  clean_up_after_killed_runs(final_);

  const fs::file_status status = fs::symlink_status(final_, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      throw OutputError(final_.string(), fs::is_symlink(status) ? "a symbolic link is in the way (give a folder)"
                                                                : "a file is in the way (give a folder)");
    }
    if (!fs::is_empty(final_, ec) && !fs::exists(final_ / marker, ec)) {
      throw InputError(final_.string(), 0, "",
                       fmt::format("the folder is not empty and holds no earlier output (no {}); a run replaces "
                                   "the whole output folder, so give a new or empty folder",
                                   marker.string()));
    }
  }
  staging_ = parent / fmt::format(".{}{}{}", final_.filename().string(), kStaging, ::getpid());
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec) {
    throw OutputError(final_.string(), fmt::format("cannot create {} beside it: {}", staging_.filename().string(),
                                                   ec ? ec.message() : "it exists"));
  }
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedFolder::commit() {
  if (committed_) return;
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(final_, ec))) {
    fs::rename(staging_, final_, ec);
    if (ec) throw OutputError(final_.string(), ec.message());
    committed_ = true;
    return;
  }
  // One atomic step: the destination is the old output until it is the new one.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;
    fs::remove_all(staging_, ec);  // now the previous output
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
    throw OutputError(final_.string(), std::strerror(errno));
  }
  // A file system without RENAME_EXCHANGE: two renames; a kill between them is
  // repaired by the next run (clean_up_after_killed_runs).
  const fs::path old = final_.parent_path() / fmt::format(".{}{}{}", final_.filename().string(), kOld, ::getpid());
  fs::rename(final_, old, ec);
  if (ec) throw OutputError(final_.string(), ec.message());
  fs::rename(staging_, final_, ec);
  if (ec) {
    std::error_code ignore;
    fs::rename(old, final_, ignore);
    throw OutputError(final_.string(), ec.message());
  }
  committed_ = true;
  fs::remove_all(old, ec);
}

void check_output_folder_against_inputs(const fs::path& out_dir, const fs::path& survey_folder,
                                        const std::vector<fs::path>& inputs) {
  const fs::path out = normal_absolute(out_dir);
  const fs::path survey = normal_absolute(survey_folder);
  if (is_within(out, survey)) {
    throw InputError(out_dir.string(), 0, "",
                     fmt::format("the output folder is {}the survey folder {}: its files would overwrite or mix "
                                 "with the survey's; give a folder outside it",
                                 out == survey ? "" : "inside ", survey.string()));
  }
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    if (is_within(normal_absolute(input), out)) {
      throw InputError(out_dir.string(), 0, "",
                       fmt::format("the output folder holds the input {}; a run replaces the whole output folder, "
                                   "so give another one",
                                   input.string()));
    }
  }
}

OutputError StagedFolder::shown_as_final(const OutputError& error) const {
  const std::string staging = staging_.string(), path = error.path();
  if (path.compare(0, staging.size(), staging) != 0) return error;
  const std::string shown = final_.string() + path.substr(staging.size());
  return OutputError(shown, error.reason() + "; " + final_.string() + " is left as it was");
}

}  // namespace tmls
