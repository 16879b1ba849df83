#pragma once
// Helpers shared by the fuzz targets (tests/fuzz/README.md). The readers of files take a path:
// the input is written to one scratch file per process (in $TMPDIR, else /tmp) and read back.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <unistd.h>

namespace vantage::fuzz {

/// Removes the scratch file when the process ends.
struct ScratchFile {
  std::filesystem::path path;
  ~ScratchFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

/// Writes `data` to this process's scratch file ending in `extension` ("ply", "bt") and returns
/// its path. The file is rewritten by every call (one input at a time).
inline std::filesystem::path scratch_file(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  static ScratchFile file;
  const char* tmp = std::getenv("TMPDIR");
  const std::filesystem::path dir = tmp && *tmp ? tmp : "/tmp";
  const auto path = dir / ("vantage_fuzz_" + std::to_string(::getpid()) + "." + extension);
  if (file.path != path) {
    std::error_code ignored;
    if (!file.path.empty()) std::filesystem::remove(file.path, ignored);
    file.path = path;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write the scratch file %s\n", path.c_str());
    std::abort();  // a broken harness must not look like a clean run
  }
  return path;
}

}  // namespace vantage::fuzz
