// Small checks every command of the CLI shares.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>

namespace candela {

// The extension of p in lower case, with its dot (".exr"), or "" when there is none.
std::string lowercase_extension(const std::filesystem::path& p);

// Fails before rendering when an output could not be written afterwards: UserError naming `option` and
// `path` for an extension not in `extensions`, a directory that does not exist or is not writable.
void check_output_file(const std::string& option, const std::string& path, std::initializer_list<const char*> extensions);

// "WIDTHxHEIGHT" (both positive); UserError naming --resolution otherwise.
std::pair<int, int> parse_size(const std::string& s);

}  // namespace candela
