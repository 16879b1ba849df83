// OctoMap export benchmark: write_octomap (top-down build) against the per-voxel setNodeValue
// writer it replaced (tests/unit/map/octomap_reference.hpp), on a grid like the mapping service's
// final map: a large free region (~12 M voxels on the full 256^3 grid), scattered occupied voxels.
//   octomap_export_bench [--dims N] [--no-reference] [--check]
// --check: exit 1 unless both writers give byte-identical files (never checks times).

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <unistd.h>

#include "octomap_reference.hpp"
#include "vantage/map/octomap_io.hpp"

using namespace vantage::map;

namespace {

std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename F>
double time_ms(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int n = 256;
  bool reference = true, check = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--dims") && i + 1 < argc) n = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-reference")) reference = false;
    else if (!std::strcmp(argv[i], "--check")) check = true;
    else {
      std::fprintf(stderr, "usage: %s [--dims N] [--no-reference] [--check]\n", argv[0]);
      return 2;
    }
  }
  if (n < 16) n = 16;
  GridSpec g;
  g.dims = {n, n, n};
  // Free: all but an 8-voxel rim in x/y and the top 15% in z; 0.12% of the voxels occupied.
  OccupancyMap occ(g);
  const int rim = n / 32, top = n * 85 / 100;
  for (int z = 0; z < top; ++z)
    for (int y = rim; y < n - rim; ++y)
      for (int x = rim; x < n - rim; ++x) occ.set_state(g.index({x, y, z}), Occupancy::kFree);
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::uint32_t> voxel(0, static_cast<std::uint32_t>(g.voxel_count() - 1));
  for (std::size_t k = 0; k < g.voxel_count() * 12 / 10000; ++k) occ.set_state(voxel(rng), Occupancy::kOccupied);
  // The same states with log-odds that vary (every occupied voxel its own value band).
  ProbabilisticMap prob(g);
  std::uniform_int_distribution<int> q_hi(prob.hit_q(), prob.clamp_max_q());
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
    const Occupancy s = occ.at_index(i);
    if (s == Occupancy::kFree) prob.set_log_odds(i, prob.clamp_min_q());
    else if (s == Occupancy::kOccupied) prob.set_log_odds(i, static_cast<std::int8_t>(q_hi(rng)));
  }
  std::printf("grid %d^3: %zu free, %zu occupied, %zu unknown voxels\n", n, occ.count(Occupancy::kFree), occ.count(Occupancy::kOccupied),
              occ.count(Occupancy::kUnknown));
  std::printf("%-34s %12s %12s %8s %10s %s\n", "map / file", "ours ms", "per-voxel ms", "ratio", "bytes", "same file");
  const auto dir = std::filesystem::temp_directory_path();
  bool all_same = true;
  auto row = [&](const char* name, const auto& map, const char* ext) {
    const auto ours = dir / (std::to_string(::getpid()) + "_ours" + ext), ref = dir / (std::to_string(::getpid()) + "_ref" + ext);
    bool ok = true;
    const double t_ours = time_ms([&] { ok = ok && write_octomap(map, ours).has_value(); });
    double t_ref = 0;
    if (reference) t_ref = time_ms([&] { ok = ok && test::reference_write_octomap(map, ref); });
    const bool same = !reference || slurp(ours) == slurp(ref);
    all_same = all_same && ok && same;
    char ratio[32] = "-", ref_ms[32] = "-";
    if (reference) {
      std::snprintf(ratio, sizeof ratio, "%.0fx", t_ref / t_ours);
      std::snprintf(ref_ms, sizeof ref_ms, "%.1f", t_ref);
    }
    std::printf("%-34s %12.1f %12s %8s %10zu %s\n", (std::string(name) + " " + ext).c_str(), t_ours,
                ref_ms, ratio,
                static_cast<std::size_t>(std::filesystem::file_size(ours)), !ok ? "WRITE FAILED" : reference ? (same ? "yes" : "NO") : "-");
    std::filesystem::remove(ours);
    std::filesystem::remove(ref);
  };
  row("OccupancyMap", occ, ".bt");
  row("ProbabilisticMap", prob, ".bt");
  row("ProbabilisticMap", prob, ".ot");
  return check && !all_same ? 1 : 0;
}
