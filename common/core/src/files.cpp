#include "vantage/core/files.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

namespace vantage {

Expected<void> write_text_atomically(const std::filesystem::path& file, std::string_view text) {
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) return fail(ErrorCode::kIoError, file.parent_path().string() + ": cannot be created: " + ec.message());
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return fail(ErrorCode::kIoError, tmp.string() + ": cannot be written: " + std::strerror(errno));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) return fail(ErrorCode::kIoError, tmp.string() + ": write failed: " + std::strerror(errno));
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) return fail(ErrorCode::kIoError, file.string() + ": cannot be replaced: " + ec.message());
  return {};
}

Expected<std::string> read_whole_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail(ErrorCode::kIoError, file.string() + ": cannot be read: " + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fail(ErrorCode::kIoError, file.string() + ": read failed: " + std::strerror(errno));
  return text;
}

}  // namespace vantage
