// Writing files so that an interrupted or failed write never leaves a partial file behind.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace candela {

// Writes `bytes` to a temporary ".<name>.tmp-<pid>-<n>" beside `path`, fsyncs it and renames it over
// `path`: a reader sees the old file or the complete new one. On failure the temporary is removed and
// UserError "<path>: cannot write: <reason>" is thrown.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// The whole content of `path`, which must be a regular file (or a symlink to one). A FIFO, a directory
// or a device is refused without waiting (a FIFO is never opened for reading, which would block until a
// writer comes). Throws UserError "<path>: cannot read <what>: <reason>", the reason being "no such
// file", "not a regular file" or the system's.
std::string read_regular_file(const std::filesystem::path& path, std::string_view what);

}  // namespace candela
