#include "vantage/map/probabilistic_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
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
  const Eigen::Vector3i bd = (spec.dims.array() + (kBrick - 1)) / kBrick;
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
  for (int a = 0; a < 3; ++a) {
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

MapDelta ProbabilisticMap::update_bricks(BrickBits& hits, BrickBits& misses, int threads, std::size_t* misses_applied) {
  MapDelta d{version(), version() + 1, {}};
  const auto& spec = map_.spec();
  if (hits.dims() != spec.dims || misses.dims() != spec.dims)
    throw std::invalid_argument("ProbabilisticMap::update_bricks: bit sets sized for another grid");
  const Eigen::Vector3i bd = hits.brick_dims();
  const auto nx = static_cast<std::uint32_t>(spec.dims.x()), ny = static_cast<std::uint32_t>(spec.dims.y());
  const int nz = spec.dims.z();
  const auto bdx = static_cast<std::size_t>(bd.x()), bdy = static_cast<std::size_t>(bd.y());
  const std::uint64_t* hw = hits.words();
  const std::uint64_t* mw = misses.words();
  std::int8_t* const lo = log_odds_.data();
  // Linear index order (z, then y, then x) over the marked bricks of each brick layer: a voxel row
  // of a brick is one byte of its line, so the delta comes out sorted without a sort.
  auto run = [&](int bz0, int bz1, std::vector<std::pair<std::uint32_t, Occupancy>>& out, std::size_t& n_miss) {
    std::vector<std::uint32_t> list;     // marked bricks of the layer, by row
    std::vector<std::size_t> start(bdy + 1);
    for (int bz = bz0; bz < bz1; ++bz) {
      list.clear();
      for (std::size_t by = 0; by < bdy; ++by) {
        start[by] = list.size();
        const std::size_t b0 = bdx * (by + bdy * static_cast<std::size_t>(bz));
        for (std::size_t bx = 0; bx < bdx; ++bx)
          if (hits.brick_marked(b0 + bx) || misses.brick_marked(b0 + bx)) list.push_back(static_cast<std::uint32_t>(b0 + bx));
      }
      start[bdy] = list.size();
      if (list.empty()) continue;
      for (int zz = 0; zz < BrickBits::kBrick && bz * BrickBits::kBrick + zz < nz; ++zz) {
        const auto z = static_cast<std::uint32_t>(bz * BrickBits::kBrick + zz);
        for (std::size_t by = 0; by < bdy; ++by) {
          if (start[by] == start[by + 1]) continue;
          for (std::uint32_t yy = 0; yy < 8; ++yy) {
            const std::uint32_t y = static_cast<std::uint32_t>(by) * 8 + yy;
            if (y >= ny) break;
            const std::uint32_t row = nx * (y + ny * z);
            const std::uint32_t shift = 8 * yy;
            for (std::size_t k = start[by]; k < start[by + 1]; ++k) {
              const std::uint32_t b = list[k];
              const auto hb = static_cast<std::uint32_t>((hw[8 * static_cast<std::size_t>(b) + static_cast<std::size_t>(zz)] >> shift) & 0xFFu);
              const auto mb = static_cast<std::uint32_t>((mw[8 * static_cast<std::size_t>(b) + static_cast<std::size_t>(zz)] >> shift) & 0xFFu);
              std::uint32_t all = hb | mb;
              if (all == 0) continue;
              n_miss += static_cast<std::size_t>(std::popcount(mb & ~hb));
              const std::uint32_t i0 = row + static_cast<std::uint32_t>(b % bdx) * 8;
              while (all) {
                const int bit = std::countr_zero(all);
                all &= all - 1;
                const std::uint32_t i = i0 + static_cast<std::uint32_t>(bit);
                const std::int8_t old = lo[i];
                const std::int8_t now = apply_q(old, ((hb >> bit) & 1u) ? hit_q_ : miss_q_);
                if (now == old) continue;  // clamped: the common case in known free space
                lo[i] = now;
                const Occupancy so = state_of(old), sn = state_of(now);
                if (so != sn) {
                  map_.set_state(i, sn);
                  out.emplace_back(i, sn);
                }
              }
            }
          }
        }
      }
    }
  };
  std::size_t miss_lo = 0, miss_hi = 0;
  const int bz_split = bd.z() / 2;
  if (threads >= 2 && bz_split > 0) {
    std::vector<std::pair<std::uint32_t, Occupancy>> upper;
    std::thread t([&] { run(bz_split, bd.z(), upper, miss_hi); });
    run(0, bz_split, d.changes, miss_lo);
    t.join();
    d.changes.insert(d.changes.end(), upper.begin(), upper.end());
  } else {
    run(0, bd.z(), d.changes, miss_lo);
  }
  hits.clear();
  misses.clear();
  if (misses_applied != nullptr) *misses_applied = miss_lo + miss_hi;
  map_.set_version(d.new_version);
  return d;
}

}  // namespace vantage::map
