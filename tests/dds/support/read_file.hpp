#pragma once
// The tests' one way to read a file a process wrote: as text, or as JSON (header only).

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

namespace vantage::test {

/// The whole file as text ("" when it cannot be read: the assertion on its content says so).
inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// The file parsed as JSON (throws nlohmann::json::parse_error when it is not).
inline nlohmann::json read_json(const std::filesystem::path& file) { return nlohmann::json::parse(read_text(file)); }

}  // namespace vantage::test
