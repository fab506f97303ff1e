// Writing files so that an interrupted or failed write never leaves a partial file behind.
#pragma once

#include <filesystem>
#include <string_view>

namespace candela {

// Writes `bytes` to a temporary ".<name>.tmp-<pid>-<n>" beside `path`, fsyncs it and renames it over
// `path`: a reader sees the old file or the complete new one. On failure the temporary is removed and
// UserError "<path>: cannot write: <reason>" is thrown.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace candela
