#pragma once
// The digest cyclone_reader.c prints for each sample, computed here from the Fast DDS types: FNV-1a
// 64 over every field in IDL order (integers and enums little endian at their size, floats by
// their IEEE bits, strings and sequences as a uint32 length then the elements). Two sides that
// print the same digest hold the same values, bit for bit (NaN payloads included).

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include <vantage/msg/map.h>
#include <vantage/msg/sensor.h>
#include <vantage/msg/status.h>

namespace vantage::test {

static_assert(std::endian::native == std::endian::little, "the digest hashes values as the host holds them");

class Digest {
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= b[i];
      h_ *= 1099511628211ULL;
    }
  }
  void u32(std::uint32_t v) { bytes(&v, 4); }
  void u64(std::uint64_t v) { bytes(&v, 8); }
  void f32(float v) { bytes(&v, 4); }
  void f64(double v) { bytes(&v, 8); }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }
  void header(const msg::Header& h) {
    str(h.run_id().to_string());
    u64(h.scan_sequence());
    u64(h.stamp_ns());
    str(h.frame_id().to_string());
  }
  void vec(const msg::Vector3& v) {
    f64(v.x());
    f64(v.y());
    f64(v.z());
  }
  void pose(const msg::Pose& p) {
    vec(p.position());
    f64(p.orientation().x());
    f64(p.orientation().y());
    f64(p.orientation().z());
    f64(p.orientation().w());
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
    return buf;
  }

 private:
  std::uint64_t h_ = 14695981039346656037ULL;
};

inline std::string digest(const msg::RangeImage& m) {
  Digest d;
  d.header(m.header());
  d.u64(m.request_id());
  d.u32(m.width());
  d.u32(m.height());
  d.u32(static_cast<std::uint32_t>(m.angular_model()));
  d.f64(m.fov_rad());
  d.f64(m.min_range_m());
  d.f64(m.max_range_m());
  d.u32(static_cast<std::uint32_t>(m.ranges_m().size()));
  for (float r : m.ranges_m()) d.f32(r);
  d.pose(m.T_world_sensor());
  for (double j : m.joints_rad()) d.f64(j);
  return d.hex();
}

inline std::string digest(const msg::MapDelta& m) {
  Digest d;
  d.header(m.header());
  d.u64(m.base_version());
  d.u64(m.new_version());
  d.vec(m.grid().origin_m());
  d.f64(m.grid().voxel_m());
  for (std::uint32_t n : m.grid().dims()) d.u32(n);
  d.u32(static_cast<std::uint32_t>(m.encoding()));
  d.u32(m.change_count());
  d.u32(static_cast<std::uint32_t>(m.payload().size()));
  d.bytes(m.payload().data(), m.payload().size());
  return d.hex();
}

inline std::string digest(const msg::ServiceStatus& m) {
  Digest d;
  d.header(m.header());
  d.str(m.service().to_string());
  d.u32(static_cast<std::uint32_t>(m.state()));
  d.str(m.detail().to_string());
  d.u64(m.last_sequence());
  d.u64(m.map_version());
  d.u64(m.model_version());
  d.u64(m.processed_count());
  d.u64(m.rejected_count());
  d.u32(m.unmatched_inputs());
  d.u32(static_cast<std::uint32_t>(m.outputs().size()));
  for (const auto& o : m.outputs()) {
    d.str(o.topic().to_string());
    d.u32(o.matched_readers());
  }
  d.u32(static_cast<std::uint32_t>(m.stages().size()));
  for (const auto& s : m.stages()) {
    d.str(s.stage().to_string());
    d.f64(s.last_s());
    d.f64(s.mean_s());
    d.f64(s.max_s());
    d.u64(s.count());
  }
  return d.hex();
}

}  // namespace vantage::test
