#pragma once
// File-name helpers shared by the readers that pick a format by extension.

#include <cctype>
#include <filesystem>
#include <string>

namespace vantage {

/// The file's extension, dot included, in lower case: ".PLY" and ".ply" name the same format.
inline std::string lower_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace vantage
