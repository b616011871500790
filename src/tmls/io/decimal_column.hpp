#pragma once
// A column of doubles read from decimal text, held in about 4 bytes a value and given
// back bit for bit (docs/architecture.md "Memory"). A value that a file prints with k
// decimals is the double nearest m / 10^k for an integer m; both m and 10^k are exact
// doubles (|m| < 2^53, k <= 22), so IEEE division gives that same double back. The
// column keeps m, per block of kBlock values as a 64-bit base and 32-bit differences.
// Every value is checked on the way in (decoded and compared bit for bit); a value that
// does not come back exactly (more digits, -0, NaN) is kept as it is, and a block of
// mostly such values (angles computed in radians, say) is kept as plain doubles.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace tmls {

class DecimalColumn {
 public:
  static constexpr std::size_t kBlock = 256;

  void reserve(std::size_t n);
  void push_back(double value);
  std::size_t size() const { return blocks_.size() * kBlock + pending_size_; }
  bool empty() const { return size() == 0; }

  double operator[](std::size_t j) const {
    const std::size_t b = j / kBlock, i = j % kBlock;
    if (b == blocks_.size()) return pending_[i];
    const Block& block = blocks_[b];
    if (block.decimals == kPlainBlock) return plain_[static_cast<std::size_t>(block.base) + i];
    const std::int32_t d = differences_[block.offset + i];
    if (d == kKeptAsIs) return kept_as_is(j);
    return static_cast<double>(block.base + d) / kPowersOfTen[block.decimals];
  }

  // Bytes the values take (in use, not reserved).
  std::size_t bytes_used() const;

 private:
  struct Block {
    std::int64_t base = 0;     // mantissa the differences are from; plain_ index for a plain block
    std::uint32_t offset = 0;  // of the block's first difference in differences_
    std::uint8_t decimals = 0;
  };
  static constexpr std::uint8_t kPlainBlock = 0xff;
  static constexpr std::uint8_t kMaxDecimals = 15;
  static constexpr std::int32_t kKeptAsIs = INT32_MIN;
  static const double kPowersOfTen[kMaxDecimals + 1];

  void encode_pending();
  double kept_as_is(std::size_t j) const;

  std::vector<Block> blocks_;
  std::vector<std::int32_t> differences_;
  std::vector<double> plain_;
  std::vector<std::pair<std::size_t, double>> as_is_;  // (index, value), rising index
  double pending_[kBlock] = {};
  std::size_t pending_size_ = 0;
  std::uint8_t decimals_ = 0;  // of the last block: where the next one starts looking
};

}  // namespace tmls
