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
  residuals_.reserve(n * kMaxWidth);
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
    block.offset = residuals_.size();
    // The step: from the first to the last exact value, or 0 if that leaves wider residuals.
    std::size_t first = 0, last = kBlock;
    while (first < kBlock && !exact[first]) ++first;
    while (last > first + 1 && !exact[last - 1]) --last;
    auto residual_range = [&](std::int64_t step, std::int64_t* lo, std::int64_t* hi) {
      *lo = INT64_MAX;
      *hi = INT64_MIN;
      for (std::size_t i = first; i < kBlock; ++i) {
        if (!exact[i]) continue;
        const std::int64_t r = m[i] - m[first] - static_cast<std::int64_t>(i - first) * step;
        *lo = std::min(*lo, r);
        *hi = std::max(*hi, r);
      }
      return *hi - *lo;  // |m| < 4e15: no overflow
    };
    std::int64_t step = 0, lo = 0, hi = 0;
    if (first < kBlock && last - 1 > first) {
      const std::int64_t span = m[last - 1] - m[first], n = static_cast<std::int64_t>(last - 1 - first);
      step = (span >= 0 ? span + n / 2 : span - n / 2) / n;  // rounded
      if (step > INT32_MAX || step < INT32_MIN) step = 0;
    }
    std::int64_t lo0 = 0, hi0 = 0;
    if (first < kBlock && residual_range(step, &lo, &hi) > residual_range(0, &lo0, &hi0)) {
      step = 0;
      lo = lo0;
      hi = hi0;
    }
    // Residuals centred on 0; the width that holds them all (its lowest value marks a
    // value kept as it is, so a block with such values has a width of 1 at least).
    const std::int64_t centre = first < kBlock ? lo + (hi - lo) / 2 : 0;
    block.step = static_cast<std::int32_t>(step);
    block.base = first < kBlock ? m[first] - static_cast<std::int64_t>(first) * step + centre : 0;
    const bool all_exact = std::all_of(exact, exact + kBlock, [](bool e) { return e; });
    std::uint8_t width = 0;
    if (!all_exact || hi != lo) {
      const std::int64_t half_range = std::max(hi - centre, centre - lo);
      width = 1;
      while (width < kMaxWidth && half_range > kMaxResidual[width]) ++width;
    }
    block.width = width;
    const std::size_t index0 = blocks_.size() * kBlock;
    residuals_.resize(residuals_.size() + kBlock * width);
    unsigned char* out = residuals_.data() + block.offset;
    for (std::size_t i = 0; i < kBlock; ++i) {
      std::int64_t r = kKeptAsIs[width];
      if (exact[i]) {
        const std::int64_t d = m[i] - block.base - static_cast<std::int64_t>(i) * step;
        if (d >= -kMaxResidual[width] && d <= kMaxResidual[width]) r = d;
      }
      if (r == kKeptAsIs[width]) as_is_.emplace_back(index0 + i, pending_[i]);
      for (std::uint8_t byte = 0; byte < width; ++byte)
        *out++ = static_cast<unsigned char>(static_cast<std::uint64_t>(r) >> (8 * byte));
    }
  }
  blocks_.push_back(block);
  pending_size_ = 0;
}

namespace {

// m = base + i step + r (i in [i0, i1) of a block), as operator[] forms it, divided by
// 10^k; a value whose residual is `kept` is taken from `as_is` instead.
template <typename Residual, typename AsIs>
void decode_run(std::int64_t base, std::int64_t step, double power, std::size_t i0, std::size_t i1,
                std::int64_t kept, const Residual& residual, const AsIs& as_is, double* out) {
  for (std::size_t i = i0; i < i1; ++i, ++out) {
    const std::int64_t r = residual(i);
    *out = r == kept ? as_is(i) : static_cast<double>(base + static_cast<std::int64_t>(i) * step + r) / power;
  }
}

}  // namespace

void DecimalColumn::decode(std::size_t first, std::size_t count, double* out) const {
  const std::size_t end = first + count;
  std::size_t j = first;
  while (j < end) {
    const std::size_t b = j / kBlock, i0 = j % kBlock;
    const std::size_t i1 = std::min(kBlock, i0 + (end - j));
    if (b == blocks_.size()) {
      std::copy(pending_ + i0, pending_ + i1, out);
    } else {
      const Block& block = blocks_[b];
      if (block.decimals == kPlainBlock) {
        const double* plain = plain_.data() + static_cast<std::size_t>(block.base);
        std::copy(plain + i0, plain + i1, out);
      } else {
        // The values kept as they are come in rising index: one search for the run.
        const std::size_t j0 = b * kBlock;
        auto it = as_is_.end();
        const auto as_is = [this, j0, &it](std::size_t i) {
          if (it == as_is_.end()) {
            it = std::lower_bound(as_is_.begin(), as_is_.end(), j0 + i,
                                  [](const std::pair<std::size_t, double>& e, std::size_t index) { return e.first < index; });
          }
          while (it->first < j0 + i) ++it;
          return (it++)->second;
        };
        const unsigned char* p = residuals_.data() + block.offset;
        const double power = kPowersOfTen[block.decimals];
        const std::int64_t kept = kKeptAsIs[block.width];
        const std::int64_t step = block.step;
        // The residual() read of each width, its switch taken once for the run.
        switch (block.width) {
          case 0:
            decode_run(block.base, step, power, i0, i1, kept, [](std::size_t) { return std::int64_t{0}; }, as_is, out);
            break;
          case 1:
            decode_run(block.base, step, power, i0, i1, kept,
                       [p](std::size_t i) { return std::int64_t{static_cast<std::int8_t>(p[i])}; }, as_is, out);
            break;
          default:
            decode_run(block.base, step, power, i0, i1, kept, [this, &block](std::size_t i) { return residual(block, i); },
                       as_is, out);
            break;
        }
      }
    }
    out += i1 - i0;
    j += i1 - i0;
  }
}

void DecimalColumn::Reader::load(std::size_t j) {
  first_ = j / kBlock * kBlock;
  count_ = std::min(kBlock, column_.size() - first_);
  column_.decode(first_, count_, values_);
}

double DecimalColumn::kept_as_is(std::size_t j) const {
  const auto it = std::lower_bound(as_is_.begin(), as_is_.end(), j,
                                   [](const std::pair<std::size_t, double>& e, std::size_t index) { return e.first < index; });
  return it->second;
}

std::size_t DecimalColumn::bytes_used() const {
  return blocks_.size() * sizeof(Block) + residuals_.size() + plain_.size() * sizeof(double) +
         as_is_.size() * sizeof(as_is_[0]) + sizeof(pending_);
}

}  // namespace tmls
