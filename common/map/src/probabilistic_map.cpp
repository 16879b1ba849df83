#include "vantage/map/probabilistic_map.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <fmt/format.h>
#include <new>
#include <stdexcept>
#include <thread>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vantage::map {
namespace {

double logit(double p) { return std::log(p / (1.0 - p)); }

std::int8_t quantise(double log_odds) {
  return static_cast<std::int8_t>(std::clamp(std::lround(log_odds * ProbabilisticMap::kLogOddsScale), -127l, 127l));
}

}  // namespace

void BrickBits::Free::operator()(std::uint64_t* p) const { std::free(p); }

Expected<void> BrickBits::reset(const GridSpec& spec) {
  if (spec.dims == dims_ && storage_) {
    clear();
    return {};
  }
  Eigen::Vector3i bd;
  for (int a = 0; a < 3; ++a) bd[a] = static_cast<int>(std::bit_ceil(static_cast<std::uint32_t>(std::max(1, (spec.dims[a] + (kBrick - 1)) / kBrick))));
  const std::size_t bricks = static_cast<std::size_t>(bd.x()) * static_cast<std::size_t>(bd.y()) * static_cast<std::size_t>(bd.z());
  if ((spec.dims.array() <= 0).any() || bricks * 512 > (std::size_t{1} << 32))
    return fail(ErrorCode::kInvalidArgument, fmt::format("brick bit set: grid {}x{}x{} too large or empty", spec.dims.x(), spec.dims.y(), spec.dims.z()));
  // First touch of fresh pages is the dominant cost of a first scan on a VM (~3 us per 4 KB
  // page): 2 MB pages where the kernel grants them.
  const std::size_t bytes = bricks * 64;
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t align = bytes >= kHuge ? kHuge : 64;
  const std::size_t size = (bytes + align - 1) / align * align;
  void* p = std::aligned_alloc(align, size);
  if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (align == kHuge) (void)madvise(p, size, MADV_HUGEPAGE);
#endif
  std::memset(p, 0, size);
  storage_.reset(static_cast<std::uint64_t*>(p));
  words_ = storage_.get();
  dims_ = spec.dims;
  bdims_ = bd;
  bricks_ = bricks;
  mask_.assign((bricks + 63) / 64, 0);
  const std::uint32_t scale[3] = {1, 8, 64};
  const std::uint32_t brick_stride[3] = {512, 512 * static_cast<std::uint32_t>(bd.x()),
                                         512 * static_cast<std::uint32_t>(bd.x()) * static_cast<std::uint32_t>(bd.y())};
  const int brick_shift[3] = {9, 9 + std::countr_zero(static_cast<std::uint32_t>(bd.x())),
                              9 + std::countr_zero(static_cast<std::uint32_t>(bd.x())) + std::countr_zero(static_cast<std::uint32_t>(bd.y()))};
  for (int a = 0; a < 3; ++a) {
    const std::uint64_t high = (static_cast<std::uint64_t>(bd[a]) - 1) << brick_shift[a];
    axis_mask_[a] = static_cast<std::uint32_t>(high | (std::uint64_t{7} << (3 * a)));
    off_[a].resize(static_cast<std::size_t>(spec.dims[a]));
    for (int k = 0; k < spec.dims[a]; ++k)
      off_[a][static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(k >> 3) * brick_stride[a] + static_cast<std::uint32_t>(k & 7) * scale[a];
  }
  return {};
}

namespace {
inline std::uint64_t line_or(const std::uint64_t* l) { return (l[0] | l[1]) | (l[2] | l[3]) | (l[4] | l[5]) | (l[6] | l[7]); }
}  // namespace

void BrickBits::rebuild_mask() {
  for (std::size_t m = 0; m < mask_.size(); ++m) {
    const std::size_t b0 = m * 64, b1 = std::min(bricks_, b0 + 64);
    std::uint64_t bits = 0;
    for (std::size_t b = b0; b < b1; ++b) bits |= static_cast<std::uint64_t>(line_or(words_ + 8 * b) != 0) << (b - b0);
    mask_[m] = bits;
  }
}

void BrickBits::absorb(BrickBits& other) {
  for (std::size_t m = 0; m < mask_.size(); ++m) {
    const std::size_t b0 = m * 64, b1 = std::min(bricks_, b0 + 64);
    std::uint64_t bits = 0;
    for (std::size_t b = b0; b < b1; ++b) {
      std::uint64_t* mine = words_ + 8 * b;
      std::uint64_t* theirs = other.words_ + 8 * b;
      if (line_or(theirs) != 0) {
        for (int k = 0; k < 8; ++k) mine[k] |= theirs[k];
        std::memset(theirs, 0, 64);
      }
      bits |= static_cast<std::uint64_t>(line_or(mine) != 0) << (b - b0);
    }
    mask_[m] = bits;
    other.mask_[m] = 0;
  }
}

void BrickBits::clear() {
  for (std::size_t m = 0; m < mask_.size(); ++m) {
    std::uint64_t bits = mask_[m];
    while (bits) {
      const std::size_t b = m * 64 + static_cast<std::size_t>(std::countr_zero(bits));
      bits &= bits - 1;
      std::memset(words_ + 8 * b, 0, 64);
    }
    mask_[m] = 0;
  }
}

std::size_t BrickBits::count() const {
  std::size_t n = 0;
  for (std::size_t w = 0; w < bricks_ * 8; ++w) n += static_cast<std::size_t>(std::popcount(words_[w]));
  return n;
}

Expected<void> LogOddsSettings::validate() const {
  auto in01 = [](double p) { return p > 0.0 && p < 1.0; };
  if (!in01(prob_hit) || prob_hit <= 0.5) return fail(ErrorCode::kInvalidArgument, fmt::format("prob_hit {} not in (0.5, 1)", prob_hit));
  if (!in01(prob_miss) || prob_miss >= 0.5) return fail(ErrorCode::kInvalidArgument, fmt::format("prob_miss {} not in (0, 0.5)", prob_miss));
  if (!in01(clamp_min_prob) || !in01(clamp_max_prob) || clamp_min_prob >= occupied_prob || clamp_max_prob <= occupied_prob)
    return fail(ErrorCode::kInvalidArgument, fmt::format("clamping [{}, {}] must bracket occupied_prob {}", clamp_min_prob, clamp_max_prob, occupied_prob));
  if (std::abs(logit(clamp_min_prob)) > 3.9 || std::abs(logit(clamp_max_prob)) > 3.9)
    return fail(ErrorCode::kInvalidArgument, "clamping beyond |log-odds| 3.9 does not fit the int8 quantisation");
  return {};
}

ProbabilisticMap::ProbabilisticMap(const GridSpec& spec, const LogOddsSettings& settings)
    : settings_(settings), map_(spec), log_odds_(spec.voxel_count(), kUnknownLogOdds) {
  if (auto ok = settings_.validate(); !ok) throw ConfigError("map log-odds settings: " + ok.error().message);
  hit_q_ = quantise(logit(settings_.prob_hit));
  miss_q_ = quantise(logit(settings_.prob_miss));
  min_q_ = quantise(logit(settings_.clamp_min_prob));
  max_q_ = quantise(logit(settings_.clamp_max_prob));
  occupied_q_ = quantise(logit(settings_.occupied_prob));
  if (hit_q_ <= 0 || miss_q_ >= 0) throw ConfigError("map log-odds settings: hit/miss quantise to zero");
}

double ProbabilisticMap::probability_at(std::uint32_t index) const {
  const std::int8_t q = log_odds_[index];
  if (q == kUnknownLogOdds) return 0.5;
  return 1.0 / (1.0 + std::exp(-q / kLogOddsScale));
}


void ProbabilisticMap::set_log_odds(std::uint32_t index, std::int8_t value) {
  log_odds_[index] = value;
  map_.set_state(index, state_of(value));
}

MapDelta ProbabilisticMap::update(std::span<const std::uint32_t> hits, std::span<const std::uint32_t> misses) {
  MapDelta d{version(), version() + 1, {}};
  std::size_t h = 0, m = 0;
  auto touch = [&](std::uint32_t i, std::int8_t q) {
    const std::int8_t old = log_odds_[i];
    const std::int8_t now = apply_q(old, q);
    log_odds_[i] = now;
    const Occupancy so = state_of(old), sn = state_of(now);
    if (so != sn) {
      map_.set_state(i, sn);
      d.changes.emplace_back(i, sn);
    }
  };
  while (h < hits.size() || m < misses.size()) {
    if (m == misses.size() || (h < hits.size() && hits[h] <= misses[m])) {
      if (m < misses.size() && misses[m] == hits[h]) ++m;
      touch(hits[h++], hit_q_);
    } else {
      touch(misses[m++], miss_q_);
    }
  }
  map_.set_version(d.new_version);
  return d;
}

MapDelta ProbabilisticMap::update_bits(std::span<std::uint64_t> hit_bits, std::span<std::uint64_t> miss_bits, int threads) {
  MapDelta d{version(), version() + 1, {}};
  const std::size_t words = std::min(hit_bits.size(), miss_bits.size());
  auto run = [&](std::size_t w0, std::size_t w1, std::vector<std::pair<std::uint32_t, Occupancy>>& out) {
    out.reserve(64 * 1024);
    for (std::size_t w = w0; w < w1; ++w) {
      const std::uint64_t hb = hit_bits[w];
      std::uint64_t all = hb | miss_bits[w];
      if (all == 0) continue;
      hit_bits[w] = 0;
      miss_bits[w] = 0;
      while (all) {
        const int b = std::countr_zero(all);
        all &= all - 1;
        const auto i = static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(b));
        const std::int8_t old = log_odds_[i];
        const std::int8_t now = apply_q(old, ((hb >> b) & 1u) ? hit_q_ : miss_q_);
        log_odds_[i] = now;
        const Occupancy so = state_of(old), sn = state_of(now);
        if (so != sn) {
          map_.set_state(i, sn);
          out.emplace_back(i, sn);
        }
      }
    }
  };
  // Two threads only when the split falls on a z plane that starts a brick layer, so that the
  // brick counts each thread touches are disjoint.
  const auto& spec = map_.spec();
  const std::size_t plane = static_cast<std::size_t>(spec.dims.x()) * static_cast<std::size_t>(spec.dims.y());
  const int z_split = (spec.dims.z() / 2) / OccupancyMap::kBrick * OccupancyMap::kBrick;
  if (threads >= 2 && plane % 64 == 0 && z_split > 0) {
    const std::size_t w_split = plane * static_cast<std::size_t>(z_split) / 64;
    std::vector<std::pair<std::uint32_t, Occupancy>> upper;
    std::thread t([&] { run(w_split, words, upper); });
    run(0, w_split, d.changes);
    t.join();
    d.changes.insert(d.changes.end(), upper.begin(), upper.end());
  } else {
    run(0, words, d.changes);
  }
  map_.set_version(d.new_version);
  return d;
}

namespace {

/// Fresh pages of a large output vector cost ~3 us each to fault in on a VM; 2 MB pages where
/// the kernel grants them (transparent huge pages in "madvise" mode). A hint only.
void advise_huge(const void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto a = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t b = (a + kHuge - 1) & ~(kHuge - 1), e = (a + bytes) & ~(kHuge - 1);
  if (e > b) (void)madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace

namespace {

/// What one brick range of update_bricks() needs, by value.
struct ApplyJob {
  std::int8_t* lo;
  const std::uint8_t* st;
  OccupancyMap* om;
  const std::uint64_t* hw;
  std::uint64_t* mw;
  const std::uint64_t* hit_mask;
  const std::uint64_t* miss_mask;
  std::uint64_t* changed_mask;
  std::size_t bdx, bdy, nx, ny, nz, plane;
  unsigned lbx, lby;
  int min_q, max_q, occ_q, hit_q, miss_q;
};
struct ApplyCounts {
  std::size_t changed = 0, missed = 0;
};

/// Set bits per byte value (std::popcount is a library call without -mpopcnt).
constexpr auto kBitCount = [] {
  std::array<std::uint8_t, 256> t{};
  for (int v = 0; v < 256; ++v) t[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>((v & 1) + t[static_cast<std::size_t>(v >> 1)]);
  return t;
}();

/// 16 int8 lanes (GCC/Clang vector extension; SSE2 on x86-64), the low 8 used: a voxel row.
using I8x16 = std::int8_t __attribute__((vector_size(16)));
using U64x2 = std::uint64_t __attribute__((vector_size(16)));
using U8x16 = std::uint8_t __attribute__((vector_size(16)));

/// Byte k of the result is 0xFF where bit k of `bits` is set.
constexpr auto kByteMask = [] {
  std::array<std::uint64_t, 256> t{};
  for (int v = 0; v < 256; ++v)
    for (int k = 0; k < 8; ++k)
      if ((v >> k) & 1) t[static_cast<std::size_t>(v)] |= std::uint64_t{0xFF} << (8 * k);
  return t;
}();

/// Splatted constants of the log-odds update. Clamped steps are written without overflow: a hit
/// on base > max - hit gives max, a miss on base < min - miss gives min (all within int8).
struct RowLanes {
  I8x16 unknown, hit_q, miss_q, min_q, max_q, hit_limit, miss_limit, occ_q, occupied, free;
  explicit RowLanes(const ApplyJob& j) {
    auto splat = [](int v) {
      I8x16 x;
      for (int k = 0; k < 16; ++k) x[k] = static_cast<std::int8_t>(v);
      return x;
    };
    unknown = splat(ProbabilisticMap::kUnknownLogOdds);
    hit_q = splat(j.hit_q);
    miss_q = splat(j.miss_q);
    min_q = splat(j.min_q);
    max_q = splat(j.max_q);
    hit_limit = splat(j.max_q - j.hit_q);
    miss_limit = splat(j.min_q - j.miss_q);
    occ_q = splat(j.occ_q);
    occupied = splat(static_cast<int>(Occupancy::kOccupied));
    free = splat(static_cast<int>(Occupancy::kFree));
  }
};

/// Updates the 8 log-odds at p: bit k of `sel` selects voxel k, of `hit` makes it a hit.
/// Returns the voxels whose three-state value changed; `states` gets the new states (bytes).
inline std::uint32_t update_row(std::int8_t* p, std::uint32_t sel, std::uint32_t hit, const RowLanes& c, std::uint64_t& states) {
  std::uint64_t w;
  std::memcpy(&w, p, 8);
  const I8x16 old = reinterpret_cast<I8x16>(U64x2{w, 0});
  const I8x16 selm = reinterpret_cast<I8x16>(U64x2{kByteMask[sel], 0});
  const I8x16 hitm = reinterpret_cast<I8x16>(U64x2{kByteMask[hit & sel], 0});
  const I8x16 unk = old == c.unknown;  // all-ones lanes
  const I8x16 base = old & ~unk;        // unknown counts as 0
  // Sums in unsigned lanes (wrapping, defined); the lanes where they would overflow are replaced
  // by the clamp.
  const I8x16 up = base > c.hit_limit ? c.max_q : reinterpret_cast<I8x16>(reinterpret_cast<U8x16>(base) + reinterpret_cast<U8x16>(c.hit_q));
  const I8x16 down = base < c.miss_limit ? c.min_q : reinterpret_cast<I8x16>(reinterpret_cast<U8x16>(base) + reinterpret_cast<U8x16>(c.miss_q));
  const I8x16 now = (hitm & up) | (~hitm & down);
  const I8x16 res = (selm & now) | (~selm & old);
  const I8x16 changed = selm & (unk | ((old >= c.occ_q) ^ (now >= c.occ_q)));
  const std::uint64_t out = reinterpret_cast<U64x2>(res)[0];
  std::memcpy(p, &out, 8);
  const I8x16 st = (now >= c.occ_q) ? c.occupied : c.free;
  states = reinterpret_cast<U64x2>(st)[0];
  const std::uint64_t cm = reinterpret_cast<U64x2>(changed)[0];
  return static_cast<std::uint32_t>((((cm >> 7) & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56);
}

/// Pass 1 of update_bricks over bricks [b0, b1), brick by brick (the order is free here):
/// log-odds and states; each brick's miss words keep only the voxels whose state changed and
/// changed_mask marks the bricks that have any. A voxel row of 8 (one byte of a brick word) is
/// updated in one vector step where the grid's x size allows it.
ApplyCounts apply_bricks(const ApplyJob& job_in, std::size_t b0, std::size_t b1) {
  const ApplyJob j = job_in;  // a local copy stays in registers; the int8 stores may alias memory
  ApplyCounts n;
  constexpr bool kSwar = std::endian::native == std::endian::little;
  // Whole-row vector updates need rows of 8 inside the grid's rows (and byte order as in memory).
  const bool vector_rows = kSwar && j.nx % 8 == 0;
  const RowLanes lanes(j);
  for (std::size_t mwi = b0 / 64; mwi < (b1 + 63) / 64; ++mwi) {
    std::uint64_t bricks = j.hit_mask[mwi] | j.miss_mask[mwi];
    while (bricks) {
      const std::size_t b = mwi * 64 + static_cast<std::size_t>(std::countr_zero(bricks));
      bricks &= bricks - 1;
      if (b < b0 || b >= b1) continue;
      const auto bx = static_cast<int>(b & (j.bdx - 1)), by = static_cast<int>((b >> j.lbx) & (j.bdy - 1)),
                 bz = static_cast<int>(b >> (j.lbx + j.lby));
      // Bits outside the grid (padding bricks, rows past its edge) are never set by the walks,
      // whose segments are clipped 1e-7 voxel inside; skipped all the same, so a stray bit can
      // never index past the log-odds.
      if (static_cast<std::size_t>(bx) * 8 >= j.nx || static_cast<std::size_t>(by) * 8 >= j.ny || static_cast<std::size_t>(bz) * 8 >= j.nz) continue;
      const std::uint32_t brick = j.om->brick_index(bx, by, bz);
      const std::size_t base = static_cast<std::size_t>(bx) * 8 + j.nx * (static_cast<std::size_t>(by) * 8) +
                               j.plane * (static_cast<std::size_t>(bz) * 8);
      std::uint64_t any = 0;
      for (std::size_t zz = 0; zz < 8 && static_cast<std::size_t>(bz) * 8 + zz < j.nz; ++zz) {
        const std::uint64_t h = j.hw[8 * b + zz];
        const std::uint64_t all = h | j.mw[8 * b + zz];
        if (all == 0) continue;
        std::uint64_t changed = 0;
        for (std::uint32_t yy = 0; yy < 8 && static_cast<std::size_t>(by) * 8 + yy < j.ny; ++yy) {
          std::uint32_t sel = static_cast<std::uint32_t>(all >> (8 * yy)) & 0xFFu;
          if (sel == 0) continue;
          const std::uint32_t hb = static_cast<std::uint32_t>(h >> (8 * yy)) & 0xFFu;
          n.missed += kBitCount[sel & ~hb & 0xFFu];
          const std::size_t r = base + j.plane * zz + j.nx * yy;  // voxel (8 bx, 8 by + yy, 8 bz + zz)
          if (vector_rows) {
            // The row's 8 log-odds at once; only voxels whose state changes go one by one.
            std::uint64_t states = 0;
            const std::uint32_t c = update_row(j.lo + r, sel, hb, lanes, states);
            if (c != 0) {
              j.om->set_row_states(static_cast<std::uint32_t>(r), brick, states, c);
              changed |= static_cast<std::uint64_t>(c) << (8 * yy);
              n.changed += kBitCount[c];
            }
            continue;
          }
          // Scalar path (x size not a multiple of 8): only voxels inside the row.
          const std::size_t x0 = static_cast<std::size_t>(bx) * 8;
          if (x0 + 8 > j.nx) sel &= (1u << (j.nx - x0)) - 1u;
          while (sel) {
            const int bit = std::countr_zero(sel);
            sel &= sel - 1;
            const auto i = static_cast<std::uint32_t>(r + static_cast<std::size_t>(bit));
            const int old = j.lo[i];
            const int v = (old == ProbabilisticMap::kUnknownLogOdds ? 0 : old) + (((hb >> bit) & 1u) ? j.hit_q : j.miss_q);
            const int now = v < j.min_q ? j.min_q : (v > j.max_q ? j.max_q : v);
            if (now == old) continue;  // clamped
            j.lo[i] = static_cast<std::int8_t>(now);
            const Occupancy sn = now >= j.occ_q ? Occupancy::kOccupied : Occupancy::kFree;
            if (static_cast<Occupancy>(j.st[i]) != sn) {
              j.om->set_state(i, brick, sn);
              changed |= std::uint64_t{1} << (8 * yy + static_cast<std::uint32_t>(bit));
              ++n.changed;
            }
          }
        }
        j.mw[8 * b + zz] = changed;
        any |= changed;
      }
      if (any) j.changed_mask[b >> 6] |= std::uint64_t{1} << (b & 63);
    }
  }
  return n;
}

/// Pass 2: the changed voxels of brick layers [bz0, bz1) in linear index order (z, then y, then
/// x; a voxel row of 8 is one byte of a brick line) into out[0, ...): the delta comes out sorted
/// without a sort.
void emit_changes(const ApplyJob& job, int bz0, int bz1, std::pair<std::uint32_t, Occupancy>* out) {
  const std::uint64_t* const changed_mask = job.changed_mask;
  const std::uint64_t* const mw = job.mw;
  const std::uint8_t* const st = job.st;
  const std::size_t bdx = job.bdx, bdy = job.bdy;
  const auto nx = static_cast<std::uint32_t>(job.nx), ny = static_cast<std::uint32_t>(job.ny);
  const int nz = static_cast<int>(job.nz);
  std::vector<std::uint32_t> list, sub;  // changed bricks of a layer; those with bits in layer zz of a row
  std::vector<std::size_t> start(bdy + 1);
  for (int bz = bz0; bz < bz1; ++bz) {
    list.clear();
    for (std::size_t by = 0; by < bdy; ++by) {
      start[by] = list.size();
      const std::size_t r0 = bdx * (by + bdy * static_cast<std::size_t>(bz));
      for (std::size_t bx = 0; bx < bdx; ++bx)
        if ((changed_mask[(r0 + bx) >> 6] >> ((r0 + bx) & 63)) & 1u) list.push_back(static_cast<std::uint32_t>(r0 + bx));
    }
    start[bdy] = list.size();
    if (list.empty()) continue;
    for (int zz = 0; zz < BrickBits::kBrick && bz * BrickBits::kBrick + zz < nz; ++zz) {
      const auto z = static_cast<std::uint32_t>(bz * BrickBits::kBrick + zz);
      for (std::size_t by = 0; by < bdy; ++by) {
        sub.clear();
        for (std::size_t k = start[by]; k < start[by + 1]; ++k)
          if (mw[8 * static_cast<std::size_t>(list[k]) + static_cast<std::size_t>(zz)] != 0) sub.push_back(list[k]);
        if (sub.empty()) continue;
        for (std::uint32_t yy = 0; yy < 8; ++yy) {
          const std::uint32_t y = static_cast<std::uint32_t>(by) * 8 + yy;
          if (y >= ny) break;
          const std::uint32_t row_i = nx * (y + ny * z);
          for (const std::uint32_t b : sub) {
            std::uint32_t c = static_cast<std::uint32_t>((mw[8 * static_cast<std::size_t>(b) + static_cast<std::size_t>(zz)] >> (8 * yy)) & 0xFFu);
            const std::uint32_t i0 = row_i + 8 * static_cast<std::uint32_t>(b & (bdx - 1));
            while (c) {
              const std::uint32_t i = i0 + static_cast<std::uint32_t>(std::countr_zero(c));
              c &= c - 1;
              *out++ = {i, static_cast<Occupancy>(st[i])};
            }
          }
        }
      }
    }
  }
}

}  // namespace

MapDelta ProbabilisticMap::update_bricks(BrickBits& hits, BrickBits& misses, int threads, std::size_t* misses_applied) {
  MapDelta d{version(), version() + 1, {}};
  const auto& spec = map_.spec();
  if (hits.dims() != spec.dims || misses.dims() != spec.dims)
    throw std::invalid_argument("ProbabilisticMap::update_bricks: bit sets sized for another grid");
  const Eigen::Vector3i bd = hits.brick_dims();
  const auto nx = static_cast<std::uint32_t>(spec.dims.x()), ny = static_cast<std::uint32_t>(spec.dims.y());
  const int nz = spec.dims.z();
  const auto bdx = static_cast<std::size_t>(bd.x()), bdy = static_cast<std::size_t>(bd.y());
  std::uint64_t* const hw = hits.words();
  std::uint64_t* const mw = misses.words();
  std::int8_t* const lo = log_odds_.data();
  const std::uint8_t* const st = map_.states().data();

  const auto lbx = static_cast<unsigned>(std::countr_zero(static_cast<std::uint32_t>(bdx)));
  const auto lby = static_cast<unsigned>(std::countr_zero(static_cast<std::uint32_t>(bdy)));
  const std::size_t plane = static_cast<std::size_t>(nx) * ny;
  const std::size_t layer_bricks = bdx * bdy;
  std::vector<std::uint64_t> changed_mask(hits.mask().size(), 0);
  const ApplyJob job{lo, st, &map_, hw, mw, hits.mask().data(), misses.mask().data(), changed_mask.data(),
                     bdx, bdy, nx, ny, static_cast<std::size_t>(nz), plane, lbx, lby, min_q_, max_q_, occupied_q_, hit_q_, miss_q_};

  const int bz_split = bd.z() / 2;
  // Two threads split at a brick layer (disjoint summary bricks) that also starts a word of
  // changed_mask (no shared writes).
  const bool two = threads >= 2 && bz_split > 0 && (layer_bricks * static_cast<std::size_t>(bz_split)) % 64 == 0;
  const std::size_t b_split = layer_bricks * static_cast<std::size_t>(bz_split), b_end = layer_bricks * static_cast<std::size_t>(bd.z());
  ApplyCounts lo_half, hi_half;
  if (two) {
    std::thread t([&] { hi_half = apply_bricks(job, b_split, b_end); });
    lo_half = apply_bricks(job, 0, b_split);
    t.join();
  } else {
    lo_half = apply_bricks(job, 0, b_end);
  }
  const std::size_t changed_lo = lo_half.changed, changed_hi = hi_half.changed;
  // Exactly sized: a grown vector re-faults fresh pages at every doubling.
  const std::size_t n = changed_lo + changed_hi;
  d.changes.reserve(n);
  advise_huge(d.changes.data(), n * sizeof(d.changes[0]));
  d.changes.resize(n);
  if (two) {
    std::thread t([&] { emit_changes(job, bz_split, bd.z(), d.changes.data() + changed_lo); });
    emit_changes(job, 0, bz_split, d.changes.data());
    t.join();
  } else {
    emit_changes(job, 0, bd.z(), d.changes.data());
  }
  // Pass 1 left the changed bits in the miss words of every changed brick, including bricks
  // that held only hits (not marked in the miss set's mask).
  for (std::size_t m = 0; m < changed_mask.size(); ++m)
    for (std::uint64_t bits = changed_mask[m]; bits; bits &= bits - 1)
      std::memset(mw + 8 * (m * 64 + static_cast<std::size_t>(std::countr_zero(bits))), 0, 64);
  hits.clear();
  misses.clear();
  if (misses_applied != nullptr) *misses_applied = lo_half.missed + hi_half.missed;
  map_.set_version(d.new_version);
  return d;
}

}  // namespace vantage::map
