// Replays fuzz inputs through the fuzz targets' entry functions in an ordinary build (no libFuzzer,
// no sanitizers unless VANTAGE_SANITIZE): `vantage_fuzz_replay TARGET PATH...`, each PATH a file
// or a folder of files (the committed seed corpus and the regressions of crashes once found).
// Exit 0 when every input ran (a crash aborts the process, as it would the fuzzer), 2 on bad use.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_registry.hpp"

namespace {

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: vantage_fuzz_replay TARGET PATH...\n");
    return 2;
  }
  const std::string_view name = argv[1];
  const auto* target = std::find_if(std::begin(vantage::fuzz::kTargets), std::end(vantage::fuzz::kTargets),
                                    [&](const auto& t) { return t.name == name; });
  if (target == std::end(vantage::fuzz::kTargets)) {
    std::fprintf(stderr, "vantage_fuzz_replay: no fuzz target '%s'\n", argv[1]);
    return 2;
  }
  std::vector<std::filesystem::path> files;
  for (int i = 2; i < argc; ++i) {
    const std::filesystem::path p = argv[i];
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p)) {
        if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
      }
    } else if (std::filesystem::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "vantage_fuzz_replay: %s: no such file or folder\n", p.c_str());
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const auto bytes = read_bytes(f);
    std::fprintf(stderr, "%s: %s (%zu bytes)\n", argv[1], f.c_str(), bytes.size());
    target->run(bytes.data(), bytes.size());
  }
  std::printf("%s: %zu inputs ran\n", argv[1], files.size());
  return 0;
}
