#include "tmls/io/input_file.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include "tmls/core/error.hpp"

namespace tmls {

void check_input_file(const std::filesystem::path& path, std::string_view kind) {
  const std::string file = path.string();
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    const int e = errno;
    switch (e) {
      case ENOENT: throw InputError(file, 0, "", "file not found");
      case ELOOP: throw InputError(file, 0, "", "symbolic link loop (the path never reaches a file)");
      case ENAMETOOLONG: throw InputError(file, 0, "", "path too long for the file system");
      case ENOTDIR: throw InputError(file, 0, "", "file not found (a part of the path is not a folder)");
      default: throw InputError(file, 0, "", fmt::format("cannot read: {}", std::strerror(e)));
    }
  }
  if (S_ISDIR(st.st_mode)) throw InputError(file, 0, "", fmt::format("is a folder, expected {}", kind));
  if (!S_ISREG(st.st_mode)) {
    throw InputError(file, 0, "",
                     fmt::format("is not a regular file (a device, FIFO or socket), expected {}", kind));
  }
}

}  // namespace tmls
