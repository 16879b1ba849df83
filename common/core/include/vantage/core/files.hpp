#pragma once
// Writing a file so that a reader never sees half of it.

#include <filesystem>
#include <string_view>

#include "vantage/core/error.hpp"

namespace vantage {

/// Writes `text` to `<file>.tmp`, then renames it over `file` (atomic on one file system): a
/// reader sees the old file or the new one, and a crash mid-write leaves the old one. Creates the
/// parent folder. kIoError names the file and the reason.
Expected<void> write_text_atomically(const std::filesystem::path& file, std::string_view text);

}  // namespace vantage
