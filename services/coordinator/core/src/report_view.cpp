#include "vantage/coordinator/report_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "base64.hpp"

namespace vantage::coordinator {
namespace {

using nlohmann::json;

// 21 bits per axis: cells of 1 mm reach +-1 km, far past any workspace.
std::uint64_t cell_key(int x, int y, int z) {
  constexpr std::int64_t kBias = 1 << 20;
  return (static_cast<std::uint64_t>(x + kBias) << 42) | (static_cast<std::uint64_t>(y + kBias) << 21) |
         static_cast<std::uint64_t>(z + kBias);
}

Eigen::Vector3i cell_of(const Eigen::Vector3f& p, double cell_m) {
  return {static_cast<int>(std::floor(p.x() / cell_m)), static_cast<int>(std::floor(p.y() / cell_m)),
          static_cast<int>(std::floor(p.z() / cell_m))};
}

template <typename T>
std::string typed_base64(const std::vector<T>& values) {
  return detail::base64({reinterpret_cast<const std::uint8_t*>(values.data()), values.size() * sizeof(T)});
}

// 0.1 mm steps about the centre: a point cloud in 6 bytes a point, exact to well under the
// sensor's noise, within +-3.27 m (every workspace here is smaller).
constexpr double kQuantum_m = 1e-4;

void quantise(const Eigen::Vector3f& p, const Eigen::Vector3d& center, std::vector<std::int16_t>& out) {
  for (int a = 0; a < 3; ++a) {
    const double q = std::round((static_cast<double>(p[a]) - center[a]) / kQuantum_m);
    out.push_back(static_cast<std::int16_t>(std::clamp(q, -32767.0, 32767.0)));
  }
}

std::string quantised(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& center) {
  std::vector<std::int16_t> q;
  q.reserve(points.size() * 3);
  for (const auto& p : points) quantise(p, center, q);
  return typed_base64(q);
}

json mesh_json(const View3D::Mesh& m) {
  std::vector<float> v;
  v.reserve(m.mesh.vertices.size() * 3);
  for (const auto& p : m.mesh.vertices) v.insert(v.end(), {p.x(), p.y(), p.z()});
  std::vector<std::uint32_t> idx;
  idx.reserve(m.mesh.triangles.size() * 3);
  for (const auto& t : m.mesh.triangles)
    idx.insert(idx.end(), {static_cast<std::uint32_t>(t.x()), static_cast<std::uint32_t>(t.y()),
                           static_cast<std::uint32_t>(t.z())});
  return {{"name", m.name}, {"kind", m.kind}, {"v", typed_base64(v)}, {"i", typed_base64(idx)}};
}

void pose_floats(const geometry::Pose& T, std::vector<float>& out) {
  const Eigen::Vector3d t = T.translation();
  const Eigen::Quaterniond q(T.linear());
  out.insert(out.end(), {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z()),
                         static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                         static_cast<float>(q.w())});
}

}  // namespace

std::vector<Eigen::Vector3f> decimate_points(std::span<const Eigen::Vector3f> points, double cell_m,
                                             std::size_t max_points) {
  std::vector<Eigen::Vector3f> out;
  for (double cell = cell_m;; cell *= 1.25) {
    std::unordered_set<std::uint64_t> taken;
    taken.reserve(points.size());
    out.clear();
    for (const auto& p : points) {
      if (!p.allFinite()) continue;
      const Eigen::Vector3i c = cell_of(p, cell);
      if (taken.insert(cell_key(c.x(), c.y(), c.z())).second) out.push_back(p);
    }
    if (out.size() <= max_points) return out;
  }
}

geometry::TriangleMesh decimate_mesh(const geometry::TriangleMesh& mesh, double cell_m, std::size_t max_triangles) {
  if (mesh.size() <= max_triangles) return mesh;
  for (double cell = cell_m;; cell *= 2.0) {
    geometry::TriangleMesh out;
    std::unordered_map<std::uint64_t, int> vertex_of_cell;
    std::vector<int> remap(mesh.vertices.size());
    std::vector<Eigen::Vector3d> sum;
    std::vector<int> count;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Eigen::Vector3i c = cell_of(mesh.vertices[i], cell);
      const auto [it, added] = vertex_of_cell.emplace(cell_key(c.x(), c.y(), c.z()), static_cast<int>(sum.size()));
      if (added) {
        sum.emplace_back(Eigen::Vector3d::Zero());
        count.push_back(0);
      }
      sum[it->second] += mesh.vertices[i].cast<double>();
      ++count[it->second];
      remap[i] = it->second;
    }
    for (std::size_t k = 0; k < sum.size(); ++k) out.vertices.push_back((sum[k] / count[k]).cast<float>());
    std::unordered_set<std::uint64_t> seen;  // a triangle once, whichever way round it came
    for (const auto& t : mesh.triangles) {
      const Eigen::Vector3i r(remap[t.x()], remap[t.y()], remap[t.z()]);
      if (r.x() == r.y() || r.y() == r.z() || r.x() == r.z()) continue;
      std::array<int, 3> s{r.x(), r.y(), r.z()};
      std::sort(s.begin(), s.end());
      if (seen.insert(cell_key(s[0], s[1], s[2])).second) out.triangles.push_back(r);
    }
    if (out.size() <= max_triangles) return out;
  }
}

FirstSeen::FirstSeen(std::span<const Eigen::Vector3f> points, double cell_m)
    : cell_m_(cell_m), views_(points.size(), 0) {
  pending_.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3i c = cell_of(points[i], cell_m_);
    pending_.emplace_back(cell_key(c.x(), c.y(), c.z()), static_cast<std::uint32_t>(i));
    cell_of_.push_back(pending_.back().first);
  }
}

void FirstSeen::add_view(std::uint16_t view, std::span<const Eigen::Vector3f> cloud) {
  if (pending_.empty()) return;
  // The cloud's cells grown by one cell each way: a point near a cell border still finds its view.
  std::unordered_set<std::uint64_t> cells;
  cells.reserve(cloud.size());
  for (const auto& p : cloud) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3i c = cell_of(p, cell_m_);
    cells.insert(cell_key(c.x(), c.y(), c.z()));
  }
  std::unordered_set<std::uint64_t> grown(cells.begin(), cells.end());
  grown.reserve(cells.size() * 4);
  constexpr std::int64_t kBias = 1 << 20;
  for (const std::uint64_t k : cells) {
    const int x = static_cast<int>(static_cast<std::int64_t>(k >> 42) - kBias);
    const int y = static_cast<int>(static_cast<std::int64_t>((k >> 21) & 0x1FFFFF) - kBias);
    const int z = static_cast<int>(static_cast<std::int64_t>(k & 0x1FFFFF) - kBias);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) grown.insert(cell_key(x + dx, y + dy, z + dz));
  }
  std::erase_if(pending_, [&](const auto& entry) {
    if (!grown.contains(entry.first)) return false;
    views_[entry.second] = view;
    return true;
  });
}

ShortReason short_reason(bool registered, bool exploration, bool moved, const std::string& note,
                         std::size_t max_chars) {
  ShortReason r;
  // What became of the scan, then of the motion that followed it.
  r.status = registered ? "fused" : "not fused";
  if (moved) r.status += exploration ? ", explored" : ", moved";
  else r.status += note.find("motion rejected") != std::string::npos ? ", motion rejected" : ", stayed";
  // Clauses at the top level (a '; ' inside parentheses belongs to a detail), each cut before its
  // details, repeats left out.
  std::vector<std::string> clauses;
  int depth = 0;
  std::string current;
  const auto flush = [&] {
    std::string c = current;
    current.clear();
    // A one-word parenthesis is a code worth keeping ("discarded (too_few_points)"); others are details.
    std::size_t kept = 0;  // past the last code kept
    for (auto p = c.find(" ("); p != std::string::npos; p = c.find(" (", p + 2)) {
      const auto close = c.find(')', p);
      const bool code = close != std::string::npos && close - p <= 26 && c.substr(p + 2, close - p - 2).find(' ') == std::string::npos;
      if (!code) {
        c.resize(p);
        break;
      }
      kept = close + 1;
    }
    if (c.size() > 56) {
      if (const auto p = c.find(": ", kept); p != std::string::npos) c.resize(p);
    }
    while (!c.empty() && (c.back() == ' ' || c.back() == ',')) c.pop_back();
    if (!c.empty() && std::find(clauses.begin(), clauses.end(), c) == clauses.end()) clauses.push_back(c);
  };
  for (std::size_t i = 0; i < note.size(); ++i) {
    const char ch = note[i];
    if (ch == '(') ++depth;
    if (ch == ')') depth = std::max(0, depth - 1);
    if (depth == 0 && ch == ';' && i + 1 < note.size() && note[i + 1] == ' ') {
      flush();
      ++i;
      continue;
    }
    current += ch;
  }
  flush();
  for (const auto& c : clauses) r.line += (r.line.empty() ? "" : "; ") + c;
  if (r.line.size() > max_chars) {
    std::size_t cut = max_chars - 3;
    while (cut > 0 && (static_cast<unsigned char>(r.line[cut]) & 0xC0) == 0x80) --cut;  // not inside a UTF-8 sequence
    r.line = r.line.substr(0, cut) + "...";
  }
  return r;
}

std::string view3d_json(const View3D& view) {
  json j;
  j["center"] = {view.center_m.x(), view.center_m.y(), view.center_m.z()};
  j["radius"] = view.radius_m;
  j["quantum_m"] = kQuantum_m;
  json bodies = json::array();
  for (const auto& b : view.bodies) bodies.push_back(mesh_json(b));
  j["bodies"] = bodies;
  json links = json::array();
  for (const auto& l : view.links) links.push_back(mesh_json(l));
  j["links"] = links;
  std::vector<float> poses;
  for (const auto& per_scan : view.link_poses)
    for (const auto& T : per_scan) pose_floats(T, poses);
  j["link_poses"] = typed_base64(poses);
  std::vector<float> scans;
  for (const auto& T : view.scan_poses) pose_floats(T, scans);
  j["scan_poses"] = typed_base64(scans);
  // The path as one point list with each iteration's start offset.
  std::vector<std::uint32_t> offsets;
  std::vector<Eigen::Vector3f> path;
  for (const auto& segment : view.sensor_path) {
    offsets.push_back(static_cast<std::uint32_t>(path.size()));
    path.insert(path.end(), segment.begin(), segment.end());
  }
  offsets.push_back(static_cast<std::uint32_t>(path.size()));
  j["path_offsets"] = typed_base64(offsets);
  j["path"] = quantised(path, view.center_m);
  // Points sorted by first view: the model after view k is a prefix, drawn by count alone.
  std::vector<std::size_t> order(view.model_points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  const auto first = [&](std::size_t i) {
    const std::uint16_t v = i < view.first_view.size() ? view.first_view[i] : 0;
    return v == 0 ? std::numeric_limits<std::uint16_t>::max() : v;  // never reached: drawn with the last view
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return first(a) < first(b); });
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint32_t> per_view;  // [v - 1]: the points view v held first; the never-held ones come last
  for (const std::size_t i : order) {
    points.push_back(view.model_points[i]);
    const std::uint16_t v = i < view.first_view.size() ? view.first_view[i] : 0;
    if (v == 0) continue;
    if (per_view.size() < v) per_view.resize(v, 0);
    ++per_view[v - 1];
  }
  j["points"] = quantised(points, view.center_m);
  j["first_view_counts"] = typed_base64(per_view);
  j["unknown"] = quantised(view.unknown_voxels, view.center_m);
  j["unknown_voxel_m"] = view.unknown_voxel_m;
  j["missed"] = quantised(view.missed_points, view.center_m);
  return j.dump();
}

}  // namespace vantage::coordinator
