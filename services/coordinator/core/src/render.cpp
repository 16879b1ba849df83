#include "vantage/coordinator/render.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vantage::coordinator {
namespace {

struct Camera {
  Eigen::Matrix3d R;  // rows: screen x, screen y (up), depth (toward the viewer is smaller)
  Eigen::Vector3d centre;
  double scale = 1.0;
  int width = 0, height = 0;

  Camera(const Eigen::Vector3d& view_dir, const Eigen::AlignedBox3d& bounds, int w, int h) : width(w), height(h) {
    const Eigen::Vector3d d = view_dir.normalized();
    Eigen::Vector3d right = d.cross(Eigen::Vector3d::UnitZ());
    if (right.norm() < 1e-6) right = Eigen::Vector3d::UnitX();
    right.normalize();
    const Eigen::Vector3d up = right.cross(d);
    R.row(0) = right;
    R.row(1) = up;
    R.row(2) = d;
    centre = bounds.center();
    const double extent = std::max(bounds.sizes().norm(), 1e-6);
    scale = 0.9 * std::min(w, h) / extent;
  }
  Eigen::Vector3d project(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d c = R * (p - centre);
    return {0.5 * width + scale * c.x(), 0.5 * height - scale * c.y(), c.z()};
  }
};

Image blank(int w, int h) {
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.assign(static_cast<std::size_t>(w * h * 3), 250);
  return img;
}

void put(Image& img, int x, int y, double shade) {
  const auto i = static_cast<std::size_t>((y * img.width + x) * 3);
  const double s = std::clamp(shade, 0.0, 1.0);
  img.rgb[i] = static_cast<std::uint8_t>(40 + 150 * s);
  img.rgb[i + 1] = static_cast<std::uint8_t>(70 + 150 * s);
  img.rgb[i + 2] = static_cast<std::uint8_t>(110 + 140 * s);
}

void append_chunk(std::vector<std::uint8_t>& out, const char* type, const std::vector<std::uint8_t>& data) {
  const auto put32 = [&](std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
  };
  put32(static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  put32(static_cast<std::uint32_t>(crc32(0, out.data() + start, static_cast<uInt>(out.size() - start))));
}

}  // namespace

Image render_mesh(const geometry::TriangleMesh& mesh, const Eigen::Vector3d& view_dir, int width, int height) {
  Image img = blank(width, height);
  if (mesh.empty()) return img;
  const Eigen::AlignedBox3d bounds = mesh.bounds().cast<double>();
  const Camera cam(view_dir, bounds, width, height);
  std::vector<double> depth(static_cast<std::size_t>(width * height), std::numeric_limits<double>::infinity());
  const Eigen::Vector3d light = (-view_dir.normalized() + Eigen::Vector3d(0.3, 0.2, 0.6)).normalized();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-18) continue;
    n.normalize();
    const double shade = 0.25 + 0.75 * std::abs(n.dot(light));  // two-sided: scans give open surfaces
    const Eigen::Vector3d pa = cam.project(a), pb = cam.project(b), pc = cam.project(c);
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({pa.x(), pb.x(), pc.x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({pa.x(), pb.x(), pc.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({pa.y(), pb.y(), pc.y()}))));
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({pa.y(), pb.y(), pc.y()}))));
    const double area = (pb.x() - pa.x()) * (pc.y() - pa.y()) - (pc.x() - pa.x()) * (pb.y() - pa.y());
    if (std::abs(area) < 1e-12) continue;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((pb.x() - px) * (pc.y() - py) - (pc.x() - px) * (pb.y() - py)) / area;
        const double w1 = ((pc.x() - px) * (pa.y() - py) - (pa.x() - px) * (pc.y() - py)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * pa.z() + w1 * pb.z() + w2 * pc.z();
        auto& zbuf = depth[static_cast<std::size_t>(y * width + x)];
        if (z >= zbuf) continue;
        zbuf = z;
        put(img, x, y, shade);
      }
    }
  }
  return img;
}

Image render_points(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& view_dir, int width,
                    int height) {
  Image img = blank(width, height);
  if (points.empty()) return img;
  Eigen::AlignedBox3d bounds;
  for (const auto& p : points) bounds.extend(p.cast<double>());
  const Camera cam(view_dir, bounds, width, height);
  const double depth_range = std::max(bounds.sizes().norm(), 1e-6);
  std::vector<double> depth(static_cast<std::size_t>(width * height), std::numeric_limits<double>::infinity());
  for (const auto& p : points) {
    const Eigen::Vector3d s = cam.project(p.cast<double>());
    const double shade = 1.0 - (s.z() + 0.5 * depth_range) / depth_range;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = static_cast<int>(s.x()) + dx, y = static_cast<int>(s.y()) + dy;
        if (x < 0 || y < 0 || x >= width || y >= height) continue;
        auto& zbuf = depth[static_cast<std::size_t>(y * width + x)];
        if (s.z() >= zbuf) continue;
        zbuf = s.z();
        put(img, x, y, shade);
      }
    }
  }
  return img;
}

std::vector<std::uint8_t> encode_png(const Image& image) {
  std::vector<std::uint8_t> raw;
  raw.reserve(static_cast<std::size_t>((image.width * 3 + 1) * image.height));
  for (int y = 0; y < image.height; ++y) {
    raw.push_back(0);  // filter: none
    const auto row = image.rgb.begin() + static_cast<std::ptrdiff_t>(y * image.width * 3);
    raw.insert(raw.end(), row, row + image.width * 3);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> packed(packed_size);
  compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 6);
  packed.resize(packed_size);

  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> header;
  for (std::uint32_t v : {static_cast<std::uint32_t>(image.width), static_cast<std::uint32_t>(image.height)}) {
    for (int s = 24; s >= 0; s -= 8) header.push_back(static_cast<std::uint8_t>(v >> s));
  }
  header.insert(header.end(), {8, 2, 0, 0, 0});  // 8-bit, RGB, deflate, no filter, no interlace
  append_chunk(out, "IHDR", header);
  append_chunk(out, "IDAT", packed);
  append_chunk(out, "IEND", {});
  return out;
}

}  // namespace vantage::coordinator
