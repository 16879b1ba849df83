#include "ray_batch.hpp"

#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define VANTAGE_MAP_AVX2 1
#endif

namespace vantage::map::detail {
namespace {

std::size_t mark_scalar(std::span<const Segment> segments, const Eigen::Vector3i& dims, const BitFields& f, std::uint64_t* words) {
  std::size_t visited = 0;
  for (const Segment& s : segments)
    visited += traverse_fields(Eigen::Vector3d(s.a[0], s.a[1], s.a[2]), Eigen::Vector3d(s.b[0], s.b[1], s.b[2]), dims, f,
                               [words](std::uint32_t i) {
                                 words[i >> 6] |= std::uint64_t{1} << (i & 63);
                                 return true;
                               });
  return visited;
}

#ifdef VANTAGE_MAP_AVX2

/// The lanes of a SIMD walk in memory, where they are (re)loaded; the loops keep them in registers.
/// A lane that has marked its last voxel takes the next segment. A lane left without segments
/// stops stepping and keeps re-marking its last voxel (a no-op): its pos and flip stay.
template <int N>
struct Lanes {
  alignas(64) long long tx[N], ty[N], tz[N], dx[N], dy[N], dz[N], pos[N], flip[N], live[N], left[N];
  std::span<const Segment> segments;
  std::size_t next = 0, visited = 0;

  explicit Lanes(std::span<const Segment> s) : segments(s) {}  // every lane is loaded before use

  bool load(int k, const Eigen::Vector3i& dims, const BitFields& f) {
    if (next < segments.size()) {
      const Segment& s = segments[next++];
      const FieldWalk w = field_walk(Eigen::Vector3d(s.a[0], s.a[1], s.a[2]), Eigen::Vector3d(s.b[0], s.b[1], s.b[2]), dims, f);
      tx[k] = w.t[0];
      ty[k] = w.t[1];
      tz[k] = w.t[2];
      dx[k] = w.dt[0];
      dy[k] = w.dt[1];
      dz[k] = w.dt[2];
      pos[k] = w.pos;
      flip[k] = w.flip;
      live[k] = -1;
      left[k] = w.n;
      visited += static_cast<std::size_t>(w.n) + 1;
      return true;
    }
    tx[k] = ty[k] = tz[k] = kFieldWalkFar;
    dx[k] = dy[k] = dz[k] = 0;
    live[k] = 0;
    left[k] = -1;  // never reaches 0 again
    return false;
  }
};

using V4 = long long __attribute__((vector_size(32)));

/// Four walks side by side, one segment per lane (see Lanes). Needs at least 4 segments.
/// Each lane runs exactly traverse_fields' integer steps.
__attribute__((target("avx2"))) std::size_t mark_avx2(std::span<const Segment> segments, const Eigen::Vector3i& dims,
                                                      const BitFields& f, std::uint64_t* words) {
  Lanes<4> l(segments);
  auto load = [&](int k) { return l.load(k, dims, f); };
  int active = 0;
  for (int k = 0; k < 4; ++k) active += load(k) ? 1 : 0;
  // Vector <-> lane arrays, as intrinsics on values: a helper function taking V4 would cross the
  // non-AVX ABI, and memcpy into a vector takes its address (GCC then keeps it in memory).
#define VANTAGE_GET(v, a) (v) = reinterpret_cast<V4>(_mm256_load_si256(reinterpret_cast<const __m256i*>(a)))
#define VANTAGE_PUT(a, v) _mm256_store_si256(reinterpret_cast<__m256i*>(a), reinterpret_cast<__m256i>(v))
  V4 TX, TY, TZ, DX, DY, DZ, P, F, LIVE, L;
  const auto mxs = static_cast<long long>(f.mask[0]), mys = static_cast<long long>(f.mask[1]), mzs = static_cast<long long>(f.mask[2]);
  const V4 MX = {mxs, mxs, mxs, mxs}, MY = {mys, mys, mys, mys}, MZ = {mzs, mzs, mzs, mzs};
#define VANTAGE_GET_ALL()                                                                                              \
  VANTAGE_GET(TX, l.tx), VANTAGE_GET(TY, l.ty), VANTAGE_GET(TZ, l.tz), VANTAGE_GET(DX, l.dx), VANTAGE_GET(DY, l.dy), VANTAGE_GET(DZ, l.dz); \
  VANTAGE_GET(P, l.pos), VANTAGE_GET(F, l.flip), VANTAGE_GET(LIVE, l.live), VANTAGE_GET(L, l.left)
  VANTAGE_GET_ALL();
  const V4 zero = {0, 0, 0, 0}, one = {1, 1, 1, 1};
  while (active > 0) {
    alignas(32) long long out[4];
    const V4 o = P ^ F;
    VANTAGE_PUT(out, o);
    for (int k = 0; k < 4; ++k) {
      const auto i = static_cast<std::uint64_t>(out[k]);
      words[i >> 6] |= std::uint64_t{1} << (i & 63);
    }
    const V4 done = L == zero;
    const V4 kx = (TX <= TY) & (TX <= TZ);
    const V4 ky = (TY < TX) & (TY <= TZ);
    const V4 kz = ~(kx | ky);
    TX += kx & DX;
    TY += ky & DY;
    TZ += kz & DZ;
    const V4 m = ((MX & kx) | (MY & ky) | (MZ & kz)) & LIVE;
    P = (((P | ~m) + one) & m) | (P & ~m);
    L -= one;
    const int dm = _mm256_movemask_pd(reinterpret_cast<__m256d>(done));
    if (dm != 0) [[unlikely]] {
      VANTAGE_PUT(l.tx, TX), VANTAGE_PUT(l.ty, TY), VANTAGE_PUT(l.tz, TZ), VANTAGE_PUT(l.dx, DX), VANTAGE_PUT(l.dy, DY), VANTAGE_PUT(l.dz, DZ);
      VANTAGE_PUT(l.pos, P), VANTAGE_PUT(l.flip, F), VANTAGE_PUT(l.live, LIVE), VANTAGE_PUT(l.left, L);
      for (int k = 0; k < 4; ++k)
        if ((dm >> k) & 1 && !load(k)) {
          --active;
          l.pos[k] = out[k] ^ l.flip[k];  // back from the step past its end: the voxel just marked
        }
      VANTAGE_GET_ALL();
    }
  }
#undef VANTAGE_GET_ALL
#undef VANTAGE_GET
#undef VANTAGE_PUT
  return l.visited;
}

/// As mark_avx2 with eight lanes (AVX-512F: 32 vector registers, no spills). Needs 8 segments.
__attribute__((target("avx512f"))) std::size_t mark_avx512(std::span<const Segment> segments, const Eigen::Vector3i& dims,
                                                          const BitFields& f, std::uint64_t* words) {
  using V8 = long long __attribute__((vector_size(64)));
  Lanes<8> l(segments);
  auto load = [&](int k) { return l.load(k, dims, f); };
  int active = 0;
  for (int k = 0; k < 8; ++k) active += load(k) ? 1 : 0;
#define VANTAGE_GET(v, a) (v) = reinterpret_cast<V8>(_mm512_load_si512(static_cast<const void*>(a)))
#define VANTAGE_PUT(a, v) _mm512_store_si512(static_cast<void*>(a), reinterpret_cast<__m512i>(v))
  V8 TX, TY, TZ, DX, DY, DZ, P, F, LIVE, L;
  const auto mxs = static_cast<long long>(f.mask[0]), mys = static_cast<long long>(f.mask[1]), mzs = static_cast<long long>(f.mask[2]);
  const V8 MX = {mxs, mxs, mxs, mxs, mxs, mxs, mxs, mxs}, MY = {mys, mys, mys, mys, mys, mys, mys, mys},
           MZ = {mzs, mzs, mzs, mzs, mzs, mzs, mzs, mzs};
#define VANTAGE_GET_ALL()                                                                                              \
  VANTAGE_GET(TX, l.tx), VANTAGE_GET(TY, l.ty), VANTAGE_GET(TZ, l.tz), VANTAGE_GET(DX, l.dx), VANTAGE_GET(DY, l.dy), VANTAGE_GET(DZ, l.dz); \
  VANTAGE_GET(P, l.pos), VANTAGE_GET(F, l.flip), VANTAGE_GET(LIVE, l.live), VANTAGE_GET(L, l.left)
  VANTAGE_GET_ALL();
  const V8 one = {1, 1, 1, 1, 1, 1, 1, 1};
  while (active > 0) {
    alignas(64) long long out[8];
    const V8 o = P ^ F;
    VANTAGE_PUT(out, o);
    for (int k = 0; k < 8; ++k) {
      const auto i = static_cast<std::uint64_t>(out[k]);
      words[i >> 6] |= std::uint64_t{1} << (i & 63);
    }
    const unsigned dm = _mm512_cmpeq_epi64_mask(reinterpret_cast<__m512i>(L), _mm512_setzero_si512());
    const V8 kx = (TX <= TY) & (TX <= TZ);
    const V8 ky = (TY < TX) & (TY <= TZ);
    const V8 kz = ~(kx | ky);
    TX += kx & DX;
    TY += ky & DY;
    TZ += kz & DZ;
    const V8 m = ((MX & kx) | (MY & ky) | (MZ & kz)) & LIVE;
    P = (((P | ~m) + one) & m) | (P & ~m);
    L -= one;
    if (dm != 0) [[unlikely]] {
      VANTAGE_PUT(l.tx, TX), VANTAGE_PUT(l.ty, TY), VANTAGE_PUT(l.tz, TZ), VANTAGE_PUT(l.dx, DX), VANTAGE_PUT(l.dy, DY), VANTAGE_PUT(l.dz, DZ);
      VANTAGE_PUT(l.pos, P), VANTAGE_PUT(l.flip, F), VANTAGE_PUT(l.live, LIVE), VANTAGE_PUT(l.left, L);
      for (int k = 0; k < 8; ++k)
        if ((dm >> k) & 1u && !load(k)) {
          --active;
          l.pos[k] = out[k] ^ l.flip[k];
        }
      VANTAGE_GET_ALL();
    }
  }
#undef VANTAGE_GET_ALL
#undef VANTAGE_GET
#undef VANTAGE_PUT
  return l.visited;
}

bool have_avx512() {
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
}

bool have_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}

#endif

}  // namespace

int mark_segments_lanes(int max_lanes) {
#ifdef VANTAGE_MAP_AVX2
  if (max_lanes >= 8 && have_avx512()) return 8;
  if (max_lanes >= 4 && have_avx2()) return 4;
#else
  (void)max_lanes;
#endif
  return 1;
}

std::size_t mark_segments(std::span<const Segment> segments, const Eigen::Vector3i& dims, const BitFields& f,
                          std::uint64_t* words, int max_lanes) {
#ifdef VANTAGE_MAP_AVX2
  const int lanes = mark_segments_lanes(max_lanes);
  if (lanes == 8 && segments.size() >= 8) return mark_avx512(segments, dims, f, words);
  if (lanes >= 4 && segments.size() >= 4) return mark_avx2(segments, dims, f, words);
#else
  (void)max_lanes;
#endif
  return mark_scalar(segments, dims, f, words);
}

}  // namespace vantage::map::detail
