#pragma once
// Every input is a regular file: a device (/dev/zero), a FIFO or a socket never ends,
// and reading it would grow memory or time without bound. Called by each reader
// before it opens a file.
#include <filesystem>
#include <string_view>

namespace tmls {

// Throws InputError naming the path and why: not found, a folder, not a regular
// file, a symbolic link loop, a path too long, no permission. `kind` names what was
// expected in the message ("a CSV file", "a LAS file", ...).
void check_input_file(const std::filesystem::path& path, std::string_view kind = "a file");

}  // namespace tmls
