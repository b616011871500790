#include "tmls/io/decimal_column.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace tmls {
namespace {

// Below 2^53 every integer is a double; the margin keeps m * 10^k's rounding from
// reaching it.
constexpr double kMaxMantissa = 4.0e15;

}  // namespace

const double DecimalColumn::kPowersOfTen[kMaxDecimals + 1] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                              1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

void DecimalColumn::reserve(std::size_t n) {
  // Address space only: a page is taken when a value is stored on it.
  blocks_.reserve(n / kBlock + 1);
  differences_.reserve(n);
  plain_.reserve(n);
}

void DecimalColumn::push_back(double value) {
  pending_[pending_size_++] = value;
  if (pending_size_ == kBlock) encode_pending();
}

void DecimalColumn::encode_pending() {
  // The mantissa of v with k decimals, if v comes back from it bit for bit.
  auto mantissa = [](double v, std::uint8_t k, std::int64_t* m) {
    const double scaled = v * kPowersOfTen[k];
    if (!(std::fabs(scaled) < kMaxMantissa)) return false;  // also NaN
    *m = std::llround(scaled);
    return std::bit_cast<std::uint64_t>(static_cast<double>(*m) / kPowersOfTen[k]) == std::bit_cast<std::uint64_t>(v);
  };
  // The fewest decimals (from those of the block before, as a file keeps its format)
  // that give back most values; values that fit none are kept as they are.
  std::int64_t m[kBlock];
  bool exact[kBlock];
  std::uint8_t k = decimals_;
  std::size_t misses = 0;
  for (std::size_t i = 0; i < kBlock; ++i) {
    exact[i] = mantissa(pending_[i], k, &m[i]);
    if (exact[i]) continue;
    std::uint8_t more = k;
    std::int64_t unused = 0;
    while (more < kMaxDecimals && !mantissa(pending_[i], ++more, &unused)) {
    }
    if (more > k && mantissa(pending_[i], more, &unused)) {
      k = more;  // start over with more decimals: those before fit them too, as a rule
      i = static_cast<std::size_t>(-1);
      misses = 0;
      continue;
    }
    if (++misses > kBlock / 4) break;  // not decimals: plain doubles
  }
  Block block;
  if (misses > kBlock / 4) {
    block.decimals = kPlainBlock;
    block.base = static_cast<std::int64_t>(plain_.size());
    plain_.insert(plain_.end(), pending_, pending_ + kBlock);
  } else {
    decimals_ = k;
    block.decimals = k;
    block.offset = static_cast<std::uint32_t>(differences_.size());
    std::size_t first = 0;
    while (first < kBlock && !exact[first]) ++first;
    block.base = first < kBlock ? m[first] : 0;
    const std::size_t index0 = blocks_.size() * kBlock;
    for (std::size_t i = 0; i < kBlock; ++i) {
      const std::int64_t d = exact[i] ? m[i] - block.base : 0;
      if (exact[i] && d > INT32_MIN && d <= INT32_MAX) {
        differences_.push_back(static_cast<std::int32_t>(d));
      } else {
        differences_.push_back(kKeptAsIs);
        as_is_.emplace_back(index0 + i, pending_[i]);
      }
    }
  }
  blocks_.push_back(block);
  pending_size_ = 0;
}

double DecimalColumn::kept_as_is(std::size_t j) const {
  const auto it = std::lower_bound(as_is_.begin(), as_is_.end(), j,
                                   [](const std::pair<std::size_t, double>& e, std::size_t index) { return e.first < index; });
  return it->second;
}

std::size_t DecimalColumn::bytes_used() const {
  return blocks_.size() * sizeof(Block) + differences_.size() * sizeof(std::int32_t) + plain_.size() * sizeof(double) +
         as_is_.size() * sizeof(as_is_[0]) + sizeof(pending_);
}

}  // namespace tmls
