#include "vantage/map/octomap_io.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <span>
#include <vector>
#include <fmt/format.h>
#include <memory>

namespace vantage::map {
namespace {

constexpr int kTreeCentre = 32768;  // OctoMap's key of the voxel [0, res) on each axis

Expected<Eigen::Vector3i> lattice_offset(const GridSpec& g) {
  Eigen::Vector3i off;
  for (int a = 0; a < 3; ++a) {
    const double f = g.origin_m[a] / g.voxel_m;
    off[a] = static_cast<int>(std::lround(f));
    if (std::abs(f - off[a]) > 1e-6)
      return fail(ErrorCode::kInvalidArgument, fmt::format("octomap: grid origin {} m is not on the {} m voxel lattice", g.origin_m[a], g.voxel_m));
    if (off[a] + g.dims[a] >= kTreeCentre || off[a] <= -kTreeCentre) return fail(ErrorCode::kOutOfRange, "octomap: grid beyond the tree's key range");
  }
  return off;
}

enum class Format { kBinary, kFull };

Expected<Format> format_of(const std::filesystem::path& file) {
  const auto ext = file.extension().string();
  if (ext == ".bt") return Format::kBinary;
  if (ext == ".ot") return Format::kFull;
  return fail(ErrorCode::kInvalidArgument, fmt::format("octomap: {} is neither .bt nor .ot", file.string()));
}

// OctoMap 1.9's readers trust the stream: on a truncated or corrupt tree they read on past the
// end of the file (the bytes they then get are garbage) and build nodes without end (an 8 KB .bt
// grew to 2 GB in the fuzzer, tests/fuzz), and nest nodes deeper than the tree's 16 levels. So the
// file is read here first: its header as OctoMap reads it, then every node's bytes walked.
constexpr int kTreeDepth = 16;

struct TreeFile {
  std::string bytes;         // the whole file
  std::size_t data = 0;      // offset of the tree data, after the header's "data" line
  std::string id;
  unsigned long long size = 0;  // nodes, as the header says
};

// The header as AbstractOcTree::readHeader / readBinaryFileHeader read it: a first line, then
// keywords (id, size, res; '#' comments, unknown ones skipped to the end of their line) up to "data".
Expected<TreeFile> read_tree_file(const std::filesystem::path& file, Format fmt) {
  auto bad = [&](const std::string& why) { return fail(ErrorCode::kIoError, fmt::format("octomap: {}: {}", file.string(), why)); };
  std::ifstream in(file, std::ios::binary);
  if (!in) return bad("cannot be opened");
  TreeFile t;
  t.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  std::istringstream s(t.bytes);
  std::string line;
  const std::string first = fmt == Format::kBinary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  if (!std::getline(s, line) || line.compare(0, first.size(), first) != 0) return bad("does not start with '" + first + "'");
  const auto skip_line = [&] {
    for (int c = s.get(); s.good() && c != '\n'; c = s.get()) {
    }
  };
  bool have_data = false;
  for (std::string token; !have_data && s >> token;) {
    if (token == "data") {
      skip_line();
      have_data = true;
    } else if (token == "id") {
      s >> t.id;
    } else if (token == "size") {
      s >> t.size;
    } else if (token == "res") {
      double res = 0;
      s >> res;
    } else {
      skip_line();
    }
  }
  if (!have_data || !s) return bad("no 'data' line ends its header");
  if (t.id != "OcTree") return bad("holds a tree of type '" + t.id + "', not OcTree");
  t.data = static_cast<std::size_t>(s.tellg());
  // .bt: two bytes of child codes per inner node (2 bits a child: 01 free, 10 occupied, 11 inner);
  // .ot: a node's 4-byte log-odds and a byte of which children follow.
  std::size_t at = t.data;
  unsigned long long nodes = 0;
  std::string error;
  const std::function<bool(int)> walk = [&](int depth) -> bool {
    ++nodes;
    if (fmt == Format::kBinary) {
      if (t.bytes.size() - at < 2) return error = fmt::format("the tree data ends at byte {} inside a node", t.bytes.size()), false;
      const auto b0 = static_cast<unsigned char>(t.bytes[at]), b1 = static_cast<unsigned char>(t.bytes[at + 1]);
      at += 2;
      for (int i = 0; i < 8; ++i) {
        const unsigned code = ((i < 4 ? b0 : b1) >> (2 * (i % 4))) & 3u;
        if (code == 0) continue;
        if (code != 3) {
          ++nodes;  // a leaf: no bytes of its own
          continue;
        }
        if (depth + 1 >= kTreeDepth) return error = fmt::format("an inner node at level {} (at byte {})", depth + 1, at), false;
        if (!walk(depth + 1)) return false;
      }
      return true;
    }
    if (t.bytes.size() - at < 5) return error = fmt::format("the tree data ends at byte {} inside a node", t.bytes.size()), false;
    const auto children = static_cast<unsigned char>(t.bytes[at + 4]);
    at += 5;
    if (children != 0 && depth >= kTreeDepth) return error = fmt::format("a node below level {} (at byte {})", kTreeDepth, at), false;
    for (int i = 0; i < 8; ++i) {
      if ((children >> i) & 1u) {
        if (!walk(depth + 1)) return false;
      }
    }
    return true;
  };
  if (t.size > 0) {
    if (!walk(0)) return bad(error);
    // A .bt's header counts every node; so does an .ot's.
    if (nodes != t.size) return bad(fmt::format("its header says {} nodes, its data holds {}", t.size, nodes));
  }
  return t;
}

/// OcTree with a way to plant the root, so the tree can be built top-down through the public
/// createNodeChild() instead of one setNodeValue() descent per voxel.
class BuildTree : public octomap::OcTree {
 public:
  using octomap::OcTree::OcTree;
  octomap::OcTreeNode* create_root() {
    root = new octomap::OcTreeNode();
    ++tree_size;
    size_changed = true;
    return root;
  }
};

/// Voxel value codes: 0..255 index a log-odds table; the two negatives mark cells of the pyramid.
constexpr std::int16_t kUnknownCode = -1;  // no known voxel (also: outside the grid)
constexpr std::int16_t kMixedCode = -2;    // known voxels of different values, or known and unknown

/// Per-axis summary pyramid over TREE keys: level j cell p covers the keys with prefix
/// (base[j] + p) << j, i.e. one aligned 2^j cube of the tree, clipped by nothing (keys outside the
/// grid count as unknown). A cell holds the common code of its cube, or kMixedCode.
struct Pyramid {
  static constexpr int kLevels = 16;  // octomap's tree depth
  std::array<Eigen::Vector3i, kLevels + 1> base, size;
  std::array<std::vector<std::int16_t>, kLevels + 1> cell;  // level 0 unused (the voxels themselves)

  std::int16_t at(int level, const Eigen::Vector3i& p) const {
    if ((p.array() < 0).any() || (p.array() >= size[level].array()).any()) return kUnknownCode;
    const auto& n = size[level];
    return cell[level][static_cast<std::size_t>(p.x()) + static_cast<std::size_t>(n.x()) * (static_cast<std::size_t>(p.y()) + static_cast<std::size_t>(n.y()) * static_cast<std::size_t>(p.z()))];
  }
};

/// Builds the pyramid from level-0 codes `code_of(grid index)`; `lo` is the tree key of grid voxel 0.
template <typename CodeOf>
Pyramid build_pyramid(const GridSpec& g, const Eigen::Vector3i& lo, CodeOf&& code_of) {
  Pyramid py;
  for (int j = 0; j <= Pyramid::kLevels; ++j)
    for (int a = 0; a < 3; ++a) {
      py.base[j][a] = lo[a] >> j;
      py.size[j][a] = ((lo[a] + g.dims[a] - 1) >> j) - py.base[j][a] + 1;
    }
  // Level 1 straight from the voxels: each cell reads two x-pairs from each of four grid rows
  // (a row outside the grid, or x outside it, reads as unknown).
  {
    const Eigen::Vector3i n = py.size[1];
    const Eigen::Vector3i shift = 2 * py.base[1] - py.base[0];  // grid coordinate of a cell's first child
    auto& out = py.cell[1];
    out.resize(static_cast<std::size_t>(n.x()) * static_cast<std::size_t>(n.y()) * static_cast<std::size_t>(n.z()));
    std::size_t o = 0;
    for (int z = 0; z < n.z(); ++z)
      for (int y = 0; y < n.y(); ++y, o += static_cast<std::size_t>(n.x())) {
        std::array<bool, 4> row_in{};
        std::array<std::uint32_t, 4> row_start{};
        for (int r = 0; r < 4; ++r) {
          const int gy = 2 * y + shift.y() + (r & 1), gz = 2 * z + shift.z() + (r >> 1);
          row_in[static_cast<std::size_t>(r)] = gy >= 0 && gy < g.dims.y() && gz >= 0 && gz < g.dims.z();
          if (row_in[static_cast<std::size_t>(r)]) row_start[static_cast<std::size_t>(r)] = g.index({0, gy, gz});
        }
        for (int x = 0; x < n.x(); ++x) {
          const int gx = 2 * x + shift.x();
          const bool in0 = gx >= 0, in1 = gx + 1 < g.dims.x();
          std::int16_t first = kMixedCode;
          bool mixed = false;
          for (std::size_t r = 0; r < 4 && !mixed; ++r) {
            const std::int16_t a = row_in[r] && in0 ? code_of(row_start[r] + static_cast<std::uint32_t>(gx)) : kUnknownCode;
            const std::int16_t b = row_in[r] && in1 ? code_of(row_start[r] + static_cast<std::uint32_t>(gx + 1)) : kUnknownCode;
            if (r == 0) first = a;
            mixed = a != first || b != first;
          }
          out[o + static_cast<std::size_t>(x)] = mixed ? kMixedCode : first;
        }
      }
  }
  for (int j = 2; j <= Pyramid::kLevels; ++j) {
    const Eigen::Vector3i n = py.size[j];
    auto& out = py.cell[j];
    out.resize(static_cast<std::size_t>(n.x()) * static_cast<std::size_t>(n.y()) * static_cast<std::size_t>(n.z()));
    // Child c of cell p sits at 2 * (base[j] + p) + bit - base[j - 1] on level j - 1.
    const Eigen::Vector3i shift = 2 * py.base[j] - py.base[j - 1];
    std::size_t o = 0;
    for (int z = 0; z < n.z(); ++z)
      for (int y = 0; y < n.y(); ++y)
        for (int x = 0; x < n.x(); ++x, ++o) {
          const Eigen::Vector3i c0 = 2 * Eigen::Vector3i(x, y, z) + shift;
          const std::int16_t first = py.at(j - 1, c0);
          bool mixed = first == kMixedCode;
          for (int k = 1; k < 8 && !mixed; ++k) mixed = py.at(j - 1, c0 + Eigen::Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1)) != first;
          out[o] = mixed ? kMixedCode : first;
        }
  }
  return py;
}

/// Builds the tree from per-voxel codes (`code_of(index)`: kUnknownCode, or an index into
/// `log_odds`) and writes it. Every aligned cube of the tree whose voxels share one value becomes a
/// single leaf, which is the tree the per-voxel insertion gives after prune(): the file is the same.
template <typename CodeOf>
Expected<void> write_tree(const GridSpec& g, const LogOddsSettings& s, const std::filesystem::path& file,
                          std::span<const float> log_odds, CodeOf&& code_of) {
  const auto fmt = format_of(file);
  if (!fmt) return std::unexpected(fmt.error());
  const auto off = lattice_offset(g);
  if (!off) return std::unexpected(off.error());
  BuildTree tree(g.voxel_m);
  tree.setProbHit(s.prob_hit);
  tree.setProbMiss(s.prob_miss);
  tree.setClampingThresMin(s.clamp_min_prob);
  tree.setClampingThresMax(s.clamp_max_prob);
  tree.setOccupancyThres(s.occupied_prob);

  const Eigen::Vector3i lo = off->array() + kTreeCentre;
  const Pyramid py = build_pyramid(g, lo, code_of);
  // Level-0 codes (grid voxels) and the pyramid above them, both addressed by tree-key prefix.
  auto code_at = [&](int level, const Eigen::Vector3i& prefix) -> std::int16_t {
    const Eigen::Vector3i p = prefix - py.base[level];
    if (level == 0) return g.contains(p) ? code_of(g.index(p)) : kUnknownCode;
    return py.at(level, p);
  };
  auto grow = [&](auto& self, octomap::OcTreeNode* node, int level, const Eigen::Vector3i& prefix) -> void {
    for (unsigned i = 0; i < 8; ++i) {
      const Eigen::Vector3i child = 2 * prefix + Eigen::Vector3i(static_cast<int>(i & 1u), static_cast<int>((i >> 1) & 1u), static_cast<int>((i >> 2) & 1u));
      const std::int16_t c = code_at(level - 1, child);
      if (c == kUnknownCode) continue;
      octomap::OcTreeNode* n = tree.createNodeChild(node, i);
      if (c == kMixedCode)
        self(self, n, level - 1, child);
      else
        n->setLogOdds(log_odds[static_cast<std::size_t>(c)]);
    }
  };
  const std::int16_t root = py.at(Pyramid::kLevels, {0, 0, 0});
  if (root != kUnknownCode) {
    octomap::OcTreeNode* r = tree.create_root();
    if (root == kMixedCode)
      grow(grow, r, Pyramid::kLevels, {0, 0, 0});
    else
      r->setLogOdds(log_odds[static_cast<std::size_t>(root)]);
  }
  tree.updateInnerOccupancy();
  bool ok = false;
  if (*fmt == Format::kBinary) {
    ok = tree.writeBinary(file.string());  // maximum likelihood + prune
  } else {
    tree.prune();  // already maximal; kept so the file never depends on that
    ok = tree.write(file.string());
  }
  if (!ok) return fail(ErrorCode::kIoError, fmt::format("octomap: cannot write {}", file.string()));
  return {};
}

/// OctoMap clamps every value it is given (setNodeValue); codes whose clamped log-odds are equal
/// are merged so that cubes OctoMap's prune() would merge are merged here too.
struct CodeTable {
  std::vector<float> log_odds;          // per canonical code
  std::array<std::int16_t, 256> canon;  // raw code -> canonical code (or kUnknownCode)
};

CodeTable make_codes(const LogOddsSettings& s, const std::array<float, 256>& raw, const std::array<bool, 256>& known) {
  const float lo = octomap::logodds(s.clamp_min_prob), hi = octomap::logodds(s.clamp_max_prob);
  CodeTable t;
  for (std::size_t r = 0; r < 256; ++r) {
    t.canon[r] = kUnknownCode;
    if (!known[r]) continue;
    const float v = std::min(std::max(raw[r], lo), hi);
    const auto it = std::find(t.log_odds.begin(), t.log_odds.end(), v);
    t.canon[r] = static_cast<std::int16_t>(it - t.log_odds.begin());
    if (it == t.log_odds.end()) t.log_odds.push_back(v);
  }
  return t;
}

}  // namespace

Expected<void> write_octomap(const OccupancyMap& map, const std::filesystem::path& file) {
  const LogOddsSettings s;
  std::array<float, 256> raw{};
  std::array<bool, 256> known{};
  raw[static_cast<std::uint8_t>(Occupancy::kFree)] = static_cast<float>(std::log(s.clamp_min_prob / (1 - s.clamp_min_prob)));
  raw[static_cast<std::uint8_t>(Occupancy::kOccupied)] = static_cast<float>(std::log(s.clamp_max_prob / (1 - s.clamp_max_prob)));
  known[static_cast<std::uint8_t>(Occupancy::kFree)] = known[static_cast<std::uint8_t>(Occupancy::kOccupied)] = true;
  const CodeTable t = make_codes(s, raw, known);
  return write_tree(map.spec(), s, file, t.log_odds, [&](std::uint32_t i) { return t.canon[static_cast<std::uint8_t>(map.at_index(i))]; });
}

Expected<void> write_octomap(const ProbabilisticMap& map, const std::filesystem::path& file) {
  std::array<float, 256> raw{};
  std::array<bool, 256> known{};
  for (int q = -128; q < 128; ++q) {
    raw[static_cast<std::uint8_t>(q)] = static_cast<float>(q / ProbabilisticMap::kLogOddsScale);
    known[static_cast<std::uint8_t>(q)] = q != ProbabilisticMap::kUnknownLogOdds;
  }
  const CodeTable t = make_codes(map.settings(), raw, known);
  const std::int8_t* q = map.log_odds().data();
  return write_tree(map.spec(), map.settings(), file, t.log_odds, [&, q](std::uint32_t i) { return t.canon[static_cast<std::uint8_t>(q[i])]; });
}

Expected<ProbabilisticMap> read_octomap(const std::filesystem::path& file, const GridSpec& spec, const LogOddsSettings& settings) {
  const auto fmt = format_of(file);
  if (!fmt) return std::unexpected(fmt.error());
  if (!std::filesystem::exists(file)) return fail(ErrorCode::kNotFound, fmt::format("octomap: {} does not exist", file.string()));
  const auto off = lattice_offset(spec);
  if (!off) return std::unexpected(off.error());
  auto checked = read_tree_file(file, *fmt);
  if (!checked) return std::unexpected(checked.error());
  std::istringstream stream(checked->bytes);
  std::unique_ptr<octomap::OcTree> tree;
  if (*fmt == Format::kBinary) {
    tree = std::make_unique<octomap::OcTree>(spec.voxel_m);
    if (!tree->readBinary(stream)) return fail(ErrorCode::kIoError, fmt::format("octomap: cannot read {}", file.string()));
  } else {
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(stream));
    auto* t = dynamic_cast<octomap::OcTree*>(any.get());
    if (!t) return fail(ErrorCode::kIoError, fmt::format("octomap: {} is not a readable OcTree", file.string()));
    any.release();
    tree.reset(t);
  }
  if (std::abs(tree->getResolution() - spec.voxel_m) > 1e-9)
    return fail(ErrorCode::kInvalidArgument, fmt::format("octomap: {} has resolution {} m, the grid {} m", file.string(), tree->getResolution(), spec.voxel_m));

  ProbabilisticMap map(spec, settings);
  const double res = spec.voxel_m;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    const bool occupied = tree->isNodeOccupied(*it);
    int q = static_cast<int>(std::lround(it->getLogOdds() * ProbabilisticMap::kLogOddsScale));
    q = std::clamp(q, static_cast<int>(map.clamp_min_q()), static_cast<int>(map.clamp_max_q()));
    // Keep OctoMap's own occupied/free decision exactly, whatever the rounding.
    if (occupied && map.state_of(static_cast<std::int8_t>(q)) != Occupancy::kOccupied) q = 0;
    if (!occupied && map.state_of(static_cast<std::int8_t>(q)) != Occupancy::kFree) q = -1;
    const octomap::point3d c = it.getCoordinate();
    const double size = it.getSize();
    const int n = std::max(1, static_cast<int>(std::lround(size / res)));
    Eigen::Vector3i lo;
    for (int a = 0; a < 3; ++a) lo[a] = static_cast<int>(std::lround((c(static_cast<unsigned>(a)) - size / 2) / res)) - (*off)[a];
    for (int z = std::max(0, lo.z()); z < std::min(spec.dims.z(), lo.z() + n); ++z)
      for (int y = std::max(0, lo.y()); y < std::min(spec.dims.y(), lo.y() + n); ++y)
        for (int x = std::max(0, lo.x()); x < std::min(spec.dims.x(), lo.x() + n); ++x)
          map.set_log_odds(spec.index({x, y, z}), static_cast<std::int8_t>(q));
  }
  return map;
}

}  // namespace vantage::map
