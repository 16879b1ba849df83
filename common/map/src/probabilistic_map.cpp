#include "vantage/map/probabilistic_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <fmt/format.h>
#include <thread>

namespace vantage::map {
namespace {

double logit(double p) { return std::log(p / (1.0 - p)); }

std::int8_t quantise(double log_odds) {
  return static_cast<std::int8_t>(std::clamp(std::lround(log_odds * ProbabilisticMap::kLogOddsScale), -127l, 127l));
}

}  // namespace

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

}  // namespace vantage::map
