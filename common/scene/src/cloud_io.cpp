#include "vantage/scene/cloud_io.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "vantage/core/path.hpp"

namespace vantage::scene {
namespace {

enum class Scalar : std::uint8_t { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

bool parse_scalar(std::string name, Scalar& out) {
  static const std::pair<const char*, Scalar> names[] = {
      {"char", Scalar::kI8},    {"int8", Scalar::kI8},     {"uchar", Scalar::kU8},   {"uint8", Scalar::kU8},
      {"short", Scalar::kI16},  {"int16", Scalar::kI16},   {"ushort", Scalar::kU16}, {"uint16", Scalar::kU16},
      {"int", Scalar::kI32},    {"int32", Scalar::kI32},   {"uint", Scalar::kU32},   {"uint32", Scalar::kU32},
      {"float", Scalar::kF32},  {"float32", Scalar::kF32}, {"double", Scalar::kF64}, {"float64", Scalar::kF64}};
  for (const auto& [n, s] : names) {
    if (name == n) {
      out = s;
      return true;
    }
  }
  return false;
}

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::kI8: case Scalar::kU8: return 1;
    case Scalar::kI16: case Scalar::kU16: return 2;
    case Scalar::kI32: case Scalar::kU32: case Scalar::kF32: return 4;
    case Scalar::kF64: return 8;
  }
  return 0;
}

// Decodes one binary scalar as double, swapping bytes when the file's endianness differs.
double decode(const unsigned char* src, Scalar s, bool swap) {
  unsigned char b[8];
  const std::size_t n = scalar_size(s);
  std::memcpy(b, src, n);
  if (swap) std::reverse(b, b + n);
  switch (s) {
    case Scalar::kI8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
    case Scalar::kU8: { std::uint8_t v; std::memcpy(&v, b, 1); return v; }
    case Scalar::kI16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::kU16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::kI32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::kU32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::kF32: { float v; std::memcpy(&v, b, 4); return v; }
    case Scalar::kF64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return NAN;
}

// A list index read as a double: -1 (out of range, refused with the face) unless it is a whole
// number an int64 holds (a cast of 1e300 would be undefined).
std::int64_t to_index(double v) {
  return v >= 0.0 && v < 9.0e18 && v == std::floor(v) ? static_cast<std::int64_t>(v) : -1;
}

bool read_binary(std::istream& in, Scalar s, bool swap, double& out) {
  unsigned char b[8];
  if (!in.read(reinterpret_cast<char*>(b), static_cast<std::streamsize>(scalar_size(s)))) return false;
  out = decode(b, s, swap);
  return true;
}

struct Property {
  std::string name;
  Scalar type = Scalar::kF32;
  bool list = false;
  Scalar count_type = Scalar::kU8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Expected<std::ifstream> open(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return fail(ErrorCode::kNotFound, "file " + path.string() + " does not exist");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(ErrorCode::kIoError, "cannot open " + path.string());
  return in;
}

void keep(std::vector<Eigen::Vector3f>& out, double x, double y, double z) {
  if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) {
    out.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  }
}

/// One PLY file: its header's elements, then their rows (ASCII or binary), keeping the vertices
/// (x, y, z; all of them, non-finite ones too, so that face indices stay valid) and, when `faces`
/// is given, the face element's index lists. Every count the header gives is checked against what
/// the file can hold before it sizes anything: a row takes at least one byte.
class PlyReader {
 public:
  PlyReader(const std::filesystem::path& path, std::ifstream& in, std::uintmax_t file_bytes)
      : path_(path), in_(in), file_bytes_(file_bytes) {}

  Expected<void> read(std::vector<Eigen::Vector3d>& vertices, std::vector<std::vector<std::int64_t>>* faces) {
    if (auto ok = read_header(); !ok) return ok;
    bool have_vertices = false;
    for (const auto& e : elements_) {
      int ix = -1, iy = -1, iz = -1, ilist = -1;
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        const auto& name = e.props[k].name;
        if (name == "x") ix = static_cast<int>(k);
        if (name == "y") iy = static_cast<int>(k);
        if (name == "z") iz = static_cast<int>(k);
        if (e.props[k].list && (name == "vertex_indices" || name == "vertex_index")) ilist = static_cast<int>(k);
      }
      const bool is_vertex = e.name == "vertex" && ix >= 0 && iy >= 0 && iz >= 0;
      const bool is_face = faces != nullptr && e.name == "face" && ilist >= 0;
      const int face_list = is_face ? ilist : -1;  // the property whose indices are kept
      if (is_vertex) vertices.reserve(e.count);
      if (is_face) faces->reserve(e.count);
      std::vector<double> values(e.props.size());
      std::vector<std::int64_t> list;
      for (std::size_t r = 0; r < e.count; ++r) {
        if (auto ok = ascii_ ? ascii_row(e, face_list, values, list) : binary_row(e, face_list, values, list); !ok) {
          return ok;
        }
        if (is_vertex) {
          vertices.emplace_back(values[static_cast<std::size_t>(ix)], values[static_cast<std::size_t>(iy)],
                                values[static_cast<std::size_t>(iz)]);
        }
        if (is_face) faces->push_back(list);
      }
      have_vertices = have_vertices || is_vertex;
      if (have_vertices && (faces == nullptr || is_face)) return {};  // nothing after them is needed
    }
    if (!have_vertices) return bad("no vertex element with x, y, z");
    return {};
  }

 private:
  std::unexpected<Error> bad(const std::string& why) const {
    return fail(ErrorCode::kIoError, path_.string() + ": " + why);
  }

  Expected<void> read_header() {
    std::string line;
    if (!std::getline(in_, line) || line.rfind("ply", 0) != 0) return bad("not a PLY file");
    std::string format;
    while (std::getline(in_, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::istringstream ss(line);
      std::string word;
      ss >> word;
      if (word == "format") {
        ss >> format;
      } else if (word == "element") {
        Element e;
        ss >> e.name >> e.count;
        if (!ss) return bad("bad element line: " + line);
        if (e.count > file_bytes_) {
          return bad("element " + e.name + " declares " + std::to_string(e.count) + " rows, more than the file's " +
                     std::to_string(file_bytes_) + " bytes hold");
        }
        elements_.push_back(e);
      } else if (word == "property") {
        if (elements_.empty()) return bad("property before any element");
        Property p;
        std::string t;
        ss >> t;
        if (t == "list") {
          std::string ct, it;
          ss >> ct >> it >> p.name;
          p.list = true;
          if (!parse_scalar(ct, p.count_type) || !parse_scalar(it, p.type)) return bad("bad list property: " + line);
        } else {
          ss >> p.name;
          if (!parse_scalar(t, p.type)) return bad("unknown property type: " + line);
        }
        elements_.back().props.push_back(p);
      } else if (word == "end_header") {
        break;
      }
    }
    if (line.rfind("end_header", 0) != 0) return bad("no end_header");
    ascii_ = format == "ascii";
    const bool big = format == "binary_big_endian";
    if (!ascii_ && !big && format != "binary_little_endian") return bad("unknown format '" + format + "'");
    swap_ = (std::endian::native == std::endian::little) == big;
    return {};
  }

  Expected<void> ascii_row(const Element& e, int face_list, std::vector<double>& values,
                           std::vector<std::int64_t>& list) {
    std::string line;
    if (!std::getline(in_, line)) return bad("file ends inside element " + e.name);
    std::istringstream ss(line);
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      if (e.props[k].list) {
        std::size_t n = 0;
        ss >> n;
        if (n > line.size()) return bad("a list of " + std::to_string(n) + " values on a row of " +
                                        std::to_string(line.size()) + " characters in element " + e.name);
        const bool keep_list = static_cast<int>(k) == face_list;
        if (keep_list) list.assign(n, -1);
        for (std::size_t j = 0; j < n; ++j) {
          double v = -1;  // a row that ends early leaves -1: an index out of range, not a guess
          ss >> v;
          if (keep_list) list[j] = to_index(v);
        }
      } else {
        ss >> values[k];
      }
    }
    if (!ss && !ss.eof()) return bad("bad row in element " + e.name);
    return {};
  }

  Expected<void> binary_row(const Element& e, int face_list, std::vector<double>& values,
                            std::vector<std::int64_t>& list) {
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      const auto& p = e.props[k];
      if (!p.list) {
        if (!read_binary(in_, p.type, swap_, values[k])) return bad("file ends inside element " + e.name);
        continue;
      }
      double n = 0;
      if (!read_binary(in_, p.count_type, swap_, n)) return bad("file ends inside element " + e.name);
      if (!(n >= 0.0 && n * static_cast<double>(scalar_size(p.type)) <= static_cast<double>(file_bytes_))) {
        return bad("a list of " + std::to_string(n) + " values in element " + e.name + ", more than the file holds");
      }
      const auto count = static_cast<std::size_t>(n);
      if (static_cast<int>(k) == face_list) {
        list.assign(count, -1);
        double v = 0;
        for (std::size_t j = 0; j < count; ++j) {
          if (!read_binary(in_, p.type, swap_, v)) return bad("file ends inside element " + e.name);
          list[j] = to_index(v);
        }
      } else {
        in_.ignore(static_cast<std::streamsize>(count * scalar_size(p.type)));
      }
    }
    return {};
  }

  const std::filesystem::path& path_;
  std::ifstream& in_;
  std::uintmax_t file_bytes_;
  std::vector<Element> elements_;
  bool ascii_ = false;
  bool swap_ = false;
};

Expected<void> parse_ply(const std::filesystem::path& path, std::vector<Eigen::Vector3d>& vertices,
                         std::vector<std::vector<std::int64_t>>* faces) {
  auto file = open(path);
  if (!file) return std::unexpected(file.error());
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (ec) return fail(ErrorCode::kIoError, path.string() + ": cannot read its size");
  return PlyReader(path, *file, file_bytes).read(vertices, faces);
}

}  // namespace

Expected<std::vector<Eigen::Vector3f>> read_ply(const std::filesystem::path& path) {
  std::vector<Eigen::Vector3d> vertices;
  if (auto ok = parse_ply(path, vertices, nullptr); !ok) return std::unexpected(ok.error());
  std::vector<Eigen::Vector3f> out;
  out.reserve(vertices.size());
  for (const auto& v : vertices) keep(out, v.x(), v.y(), v.z());
  return out;
}

Expected<geometry::TriangleMesh> read_ply_mesh(const std::filesystem::path& path) {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<std::int64_t>> faces;
  if (auto ok = parse_ply(path, vertices, &faces); !ok) return std::unexpected(ok.error());
  geometry::TriangleMesh mesh;
  mesh.vertices.reserve(vertices.size());
  for (const auto& v : vertices) mesh.vertices.push_back(v.cast<float>());
  const auto n = static_cast<std::int64_t>(vertices.size());
  auto usable = [&](std::int64_t i) { return i >= 0 && i < n && vertices[static_cast<std::size_t>(i)].allFinite(); };
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const auto& face = faces[f];
    for (std::int64_t i : face)
      if (i < 0 || i >= n) {
        return fail(ErrorCode::kIoError, path.string() + ": face " + std::to_string(f) + " has vertex index " +
                                             std::to_string(i) + " (" + std::to_string(n) + " vertices)");
      }
    // A polygon becomes a fan; points, lines and triangles on non-finite vertices carry no area.
    for (std::size_t j = 2; j < face.size(); ++j) {
      if (usable(face[0]) && usable(face[j - 1]) && usable(face[j])) {
        mesh.triangles.emplace_back(static_cast<int>(face[0]), static_cast<int>(face[j - 1]), static_cast<int>(face[j]));
      }
    }
  }
  if (mesh.empty()) return fail(ErrorCode::kIoError, path.string() + ": no triangles");
  return mesh;
}

namespace {

/// A PCD header: the fields with their sizes, types and counts, the points and the DATA kind.
struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::vector<char> types;
  std::size_t points = 0;
  std::string data;
  int ix = -1, iy = -1, iz = -1;  ///< the x, y and z fields
};

using PcdError = std::function<std::unexpected<Error>(const std::string&)>;

/// The header's lines up to DATA, checked before anything is sized by them: a point takes at
/// least one byte, a field's values are 1, 2, 4 or 8 bytes each, and x, y, z have a value each.
Expected<PcdHeader> read_pcd_header(std::ifstream& in, std::uintmax_t file_bytes, const PcdError& bad) {
  PcdHeader h;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    key = lower(key);
    if (key == "fields") {
      for (std::string f; ss >> f;) h.fields.push_back(f);
    } else if (key == "size") {
      for (std::size_t s; ss >> s;) h.sizes.push_back(s);
    } else if (key == "type") {
      for (std::string t; ss >> t;) h.types.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(t[0]))));
    } else if (key == "count") {
      for (std::size_t c; ss >> c;) h.counts.push_back(c);
    } else if (key == "points") {
      ss >> h.points;
    } else if (key == "data") {
      ss >> h.data;
      break;
    }
  }
  const auto& fields = h.fields;
  if (fields.empty()) return bad("no FIELDS line");
  if (h.counts.empty()) h.counts.assign(fields.size(), 1);
  if (h.sizes.size() != fields.size() || h.types.size() != fields.size() || h.counts.size() != fields.size()) {
    return bad("FIELDS, SIZE, TYPE and COUNT disagree in length");
  }
  for (std::size_t k = 0; k < fields.size(); ++k) {
    if (fields[k] == "x") h.ix = static_cast<int>(k);
    if (fields[k] == "y") h.iy = static_cast<int>(k);
    if (fields[k] == "z") h.iz = static_cast<int>(k);
  }
  if (h.ix < 0 || h.iy < 0 || h.iz < 0) return bad("no x, y, z fields");
  if (h.points > file_bytes) {
    return bad("POINTS " + std::to_string(h.points) + " is more than the file's " + std::to_string(file_bytes) +
               " bytes hold");
  }
  for (std::size_t k = 0; k < fields.size(); ++k) {
    if (h.sizes[k] != 1 && h.sizes[k] != 2 && h.sizes[k] != 4 && h.sizes[k] != 8) {
      return bad("field " + fields[k] + " has SIZE " + std::to_string(h.sizes[k]) + " (1, 2, 4 or 8)");
    }
    if (h.counts[k] > file_bytes || (h.counts[k] == 0 && (fields[k] == "x" || fields[k] == "y" || fields[k] == "z"))) {
      return bad("field " + fields[k] + " has COUNT " + std::to_string(h.counts[k]));
    }
  }
  return h;
}

Expected<void> read_pcd_ascii(std::ifstream& in, const PcdHeader& h, const PcdError& bad,
                              std::vector<Eigen::Vector3f>& out) {
  std::string line;
  std::vector<double> values;
  for (std::size_t r = 0; r < h.points; ++r) {
    if (!std::getline(in, line)) return bad("file ends after " + std::to_string(r) + " points");
    std::istringstream ss(line);
    values.clear();
    for (std::string tok; ss >> tok;) values.push_back(tok == "nan" || tok == "NaN" ? NAN : std::strtod(tok.c_str(), nullptr));
    // Field k starts at the sum of the counts before it.
    auto at = [&](int field) {
      std::size_t off = 0;
      for (int k = 0; k < field; ++k) off += h.counts[static_cast<std::size_t>(k)];
      return off < values.size() ? values[off] : NAN;
    };
    keep(out, at(h.ix), at(h.iy), at(h.iz));
  }
  return {};
}

/// The scalar a PCD field's TYPE and SIZE name; false for one this reader does not decode.
bool pcd_scalar(char t, std::size_t z, Scalar& s) {
  if (t == 'F' && z == 4) s = Scalar::kF32;
  else if (t == 'F' && z == 8) s = Scalar::kF64;
  else if (t == 'I' && z == 1) s = Scalar::kI8;
  else if (t == 'I' && z == 2) s = Scalar::kI16;
  else if (t == 'I' && z == 4) s = Scalar::kI32;
  else if (t == 'U' && z == 1) s = Scalar::kU8;
  else if (t == 'U' && z == 2) s = Scalar::kU16;
  else if (t == 'U' && z == 4) s = Scalar::kU32;
  else return false;
  return true;
}

Expected<void> read_pcd_binary(std::ifstream& in, const PcdHeader& h, std::uintmax_t file_bytes, const PcdError& bad,
                               std::vector<Eigen::Vector3f>& out) {
  std::size_t stride = 0;
  std::vector<std::size_t> offset(h.fields.size());
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    offset[k] = stride;
    stride += h.sizes[k] * h.counts[k];  // each term <= 8 x file size: no overflow
    if (stride > file_bytes) return bad("a point of more bytes than the file holds");
  }
  const int idx[3] = {h.ix, h.iy, h.iz};
  Scalar st[3];
  for (int k = 0; k < 3; ++k) {
    const auto f = static_cast<std::size_t>(idx[k]);
    if (!pcd_scalar(h.types[f], h.sizes[f], st[k])) return bad("unsupported x/y/z type");
  }
  std::vector<char> row(stride);
  const bool swap = std::endian::native != std::endian::little;
  for (std::size_t r = 0; r < h.points; ++r) {
    if (!in.read(row.data(), static_cast<std::streamsize>(stride))) return bad("file ends after " + std::to_string(r) + " points");
    double v[3];
    for (int k = 0; k < 3; ++k) {
      v[k] = decode(reinterpret_cast<const unsigned char*>(row.data()) + offset[static_cast<std::size_t>(idx[k])], st[k], swap);
    }
    keep(out, v[0], v[1], v[2]);
  }
  return {};
}

}  // namespace

Expected<std::vector<Eigen::Vector3f>> read_pcd(const std::filesystem::path& path) {
  auto file = open(path);
  if (!file) return std::unexpected(file.error());
  const PcdError bad = [&](const std::string& why) { return fail(ErrorCode::kIoError, path.string() + ": " + why); };
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (ec) return bad("cannot read its size");
  auto header = read_pcd_header(*file, file_bytes, bad);
  if (!header) return std::unexpected(header.error());
  std::vector<Eigen::Vector3f> out;
  out.reserve(header->points);
  if (header->data == "ascii") {
    if (auto ok = read_pcd_ascii(*file, *header, bad, out); !ok) return std::unexpected(ok.error());
    return out;
  }
  if (header->data != "binary") return bad("unsupported DATA '" + header->data + "' (ascii and binary only)");
  if (auto ok = read_pcd_binary(*file, *header, file_bytes, bad, out); !ok) return std::unexpected(ok.error());
  return out;
}

Expected<std::vector<Eigen::Vector3f>> read_cloud(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".ply") return read_ply(path);
  if (ext == ".pcd") return read_pcd(path);
  return fail(ErrorCode::kInvalidArgument, path.string() + ": unknown cloud format (expected .ply or .pcd)");
}

Expected<void> write_ply(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points, bool binary) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return fail(ErrorCode::kIoError, "cannot write " + path.string());
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\n"
      << "comment written by vantage evaluator\nelement vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const auto& p : points) {
    if (binary) {
      float v[3] = {p.x(), p.y(), p.z()};
      if constexpr (std::endian::native != std::endian::little) {
        for (auto& f : v) f = std::bit_cast<float>(std::byteswap(std::bit_cast<std::uint32_t>(f)));
      }
      out.write(reinterpret_cast<const char*>(v), sizeof(v));
    } else {
      out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    }
  }
  if (!out) return fail(ErrorCode::kIoError, "writing " + path.string() + " failed");
  return {};
}

Expected<void> write_pcd(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points, bool binary) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return fail(ErrorCode::kIoError, "cannot write " + path.string());
  out << "# .PCD v0.7 - written by vantage evaluator\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      << "COUNT 1 1 1\nWIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size()
      << "\nDATA " << (binary ? "binary" : "ascii") << "\n";
  for (const auto& p : points) {
    if (binary) {
      const float v[3] = {p.x(), p.y(), p.z()};
      out.write(reinterpret_cast<const char*>(v), sizeof(v));
    } else {
      out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    }
  }
  if (!out) return fail(ErrorCode::kIoError, "writing " + path.string() + " failed");
  return {};
}

}  // namespace vantage::scene
