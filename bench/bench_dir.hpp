#pragma once
// The benchmarks' scratch folder: $TMLS_BENCH_DIR when set (kept, so that a script
// can use the files after the run), else a temporary folder NAME-PID removed when the
// benchmark exits.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace tmls::bench {

inline const std::filesystem::path& bench_dir(const std::string& name) {
  struct Dir {
    std::filesystem::path path;
    bool owned = false;
    explicit Dir(const std::string& n) {
      const char* env = std::getenv("TMLS_BENCH_DIR");
      owned = !(env && *env);
      path = owned ? std::filesystem::temp_directory_path() / (n + "-" + std::to_string(::getpid()))
                   : std::filesystem::path(env);
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      if (owned) std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir(name);
  return dir.path;
}

}  // namespace tmls::bench
