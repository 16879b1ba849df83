#pragma once
// Little-endian serialisation of MCAP fields: an appending writer and a bounds-checked cursor.
// The cursor never reads past its span; a short field sets one error naming the field and the
// file offset, and every later read returns zeros, so a parser checks ok() once at its end.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

namespace vantage::mcap::detail {

static_assert(std::endian::native == std::endian::little, "MCAP is little endian; this code assumes a little-endian host");

using Bytes = std::vector<std::byte>;

inline void put_raw(Bytes& out, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::byte*>(data);
  out.insert(out.end(), p, p + size);
}
template <typename T>
inline void put(Bytes& out, T value) {
  put_raw(out, &value, sizeof(T));
}
inline void put_string(Bytes& out, std::string_view s) {
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.size()));
  put_raw(out, s.data(), s.size());
}
inline void put_string_map(Bytes& out, const std::map<std::string, std::string>& map) {
  std::uint32_t size = 0;
  for (const auto& [k, v] : map) size += static_cast<std::uint32_t>(8 + k.size() + v.size());
  put<std::uint32_t>(out, size);
  for (const auto& [k, v] : map) {
    put_string(out, k);
    put_string(out, v);
  }
}
/// Starts a record: opcode and a length placeholder; returns where the content starts.
inline std::size_t begin_record(Bytes& out, std::uint8_t opcode) {
  out.push_back(static_cast<std::byte>(opcode));
  put<std::uint64_t>(out, 0);
  return out.size();
}
/// Fills in the length of the record begun at `content_start`; returns the record's whole length.
inline std::uint64_t end_record(Bytes& out, std::size_t content_start) {
  const std::uint64_t length = out.size() - content_start;
  std::memcpy(out.data() + content_start - 8, &length, 8);
  return length + 9;
}

class Cursor {
 public:
  /// `base` is the file offset of data[0], for error messages.
  Cursor(std::span<const std::byte> data, std::uint64_t base) : data_(data), base_(base) {}

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return data_.size() - pos_; }
  std::uint64_t file_offset() const { return base_ + pos_; }
  std::span<const std::byte> data() const { return data_; }

  template <typename T>
  T get(std::string_view field) {
    T value{};
    if (!need(sizeof(T), field)) return value;
    std::memcpy(&value, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::uint8_t u8(std::string_view field) { return get<std::uint8_t>(field); }
  std::uint16_t u16(std::string_view field) { return get<std::uint16_t>(field); }
  std::uint32_t u32(std::string_view field) { return get<std::uint32_t>(field); }
  std::uint64_t u64(std::string_view field) { return get<std::uint64_t>(field); }

  /// `size` bytes as a view into the span.
  std::span<const std::byte> bytes(std::uint64_t size, std::string_view field) {
    if (!need(size, field)) return {};
    auto out = data_.subspan(pos_, static_cast<std::size_t>(size));
    pos_ += static_cast<std::size_t>(size);
    return out;
  }
  std::span<const std::byte> rest() {
    auto out = data_.subspan(pos_);
    pos_ = data_.size();
    return out;
  }
  std::string string(std::string_view field) {
    const std::uint32_t size = u32(field);
    auto b = bytes(size, field);
    return std::string(reinterpret_cast<const char*>(b.data()), b.size());
  }
  /// A uint32-byte-length-prefixed group (Map, Array) as a sub-cursor.
  Cursor group(std::string_view field) {
    const std::uint32_t size = u32(field);
    const std::uint64_t at = file_offset();
    auto b = bytes(size, field);
    return Cursor(b, at);
  }
  std::map<std::string, std::string> string_map(std::string_view field) {
    std::map<std::string, std::string> out;
    Cursor g = group(field);
    while (ok() && g.ok() && g.remaining() > 0) {
      std::string k = g.string(field);
      std::string v = g.string(field);
      out.emplace(std::move(k), std::move(v));
    }
    adopt(g);
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map(std::string_view field) {
    std::map<std::uint16_t, std::uint64_t> out;
    Cursor g = group(field);
    while (ok() && g.ok() && g.remaining() > 0) {
      const std::uint16_t k = g.u16(field);
      const std::uint64_t v = g.u64(field);
      out.emplace(k, v);
    }
    adopt(g);
    return out;
  }
  /// Takes a sub-cursor's error as this one's.
  void adopt(const Cursor& sub) {
    if (error_.empty() && !sub.ok()) error_ = sub.error();
  }
  void set_error(std::string message) {
    if (error_.empty()) error_ = std::move(message);
  }

 private:
  bool need(std::uint64_t size, std::string_view field) {
    if (!error_.empty()) return false;
    if (size > remaining()) {
      error_ = fmt::format("offset {}: field '{}' needs {} bytes, only {} left in its record", file_offset(), field,
                           size, remaining());
      return false;
    }
    return true;
  }

  std::span<const std::byte> data_;
  std::uint64_t base_ = 0;
  std::size_t pos_ = 0;
  std::string error_;
};

}  // namespace vantage::mcap::detail
