#pragma once
// Writing a file so that a reader never sees half of it, and reading one whole.

#include <filesystem>
#include <string>
#include <string_view>

#include "vantage/core/error.hpp"

namespace vantage {

/// Writes `text` to `<file>.tmp`, then renames it over `file` (atomic on one file system): a
/// reader sees the old file or the new one, and a crash mid-write leaves the old one. Creates the
/// parent folder. kIoError names the file and the reason.
Expected<void> write_text_atomically(const std::filesystem::path& file, std::string_view text);

/// The whole of `file`; kIoError names the file and the reason.
Expected<std::string> read_whole_file(const std::filesystem::path& file);

}  // namespace vantage
