#pragma once
// A column of doubles read from decimal text, held in 0 to 4 bytes a value and given
// back bit for bit (docs/architecture.md "Memory"). A value that a file prints with k
// decimals is the double nearest m / 10^k for an integer m; both m and 10^k are exact
// doubles (|m| < 2^53, k <= 22), so IEEE division gives that same double back. The
// column keeps m per block of kBlock values as m_i = base + i * step + r_i: a 64-bit
// base, a 32-bit step and residuals r_i in the fewest bytes (0 to 4) that hold the
// block's residuals (times at a fixed rate: step = the period, residuals 0 or a jitter).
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
    const std::int64_t r = residual(block, i);
    if (r == kKeptAsIs[block.width]) return kept_as_is(j);
    return static_cast<double>(block.base + static_cast<std::int64_t>(i) * block.step + r) /
           kPowersOfTen[block.decimals];
  }
  // Values [first, first + count) into out, the same doubles as operator[], a block at a
  // time (one look at the block's layout for all its values: for reading in order).
  void decode(std::size_t first, std::size_t count, double* out) const;
  double front() const { return (*this)[0]; }

  // The column read through a block of decoded values: for reading in order (any index
  // may be asked; one outside the block held decodes its block).
  class Reader {
   public:
    explicit Reader(const DecimalColumn& column) : column_(column) {}
    double operator[](std::size_t j) {
      if (j - first_ >= count_) load(j);  // also j < first_ (unsigned)
      return values_[j - first_];
    }

   private:
    void load(std::size_t j);
    const DecimalColumn& column_;
    std::size_t first_ = 0, count_ = 0;
    double values_[kBlock];
  };
  double back() const { return (*this)[size() - 1]; }

  // Bytes the values take (in use, not reserved).
  std::size_t bytes_used() const;

 private:
  struct Block {
    std::int64_t base = 0;     // mantissa of value 0 less its residual; plain_ index for a plain block
    std::uint64_t offset = 0;  // of the block's first residual byte in residuals_
    std::int32_t step = 0;     // mantissa step from one value to the next
    std::uint8_t decimals = 0;
    std::uint8_t width = 0;  // bytes a residual, 0 to 4
  };
  static constexpr std::uint8_t kPlainBlock = 0xff;
  static constexpr std::uint8_t kMaxDecimals = 15;
  static constexpr std::uint8_t kMaxWidth = 4;
  // Residuals of each width are within +-kMaxResidual; the one below marks a value kept
  // as it is (none at width 0, where every residual is 0).
  static constexpr std::int64_t kMaxResidual[kMaxWidth + 1] = {0, INT8_MAX, INT16_MAX, (1 << 23) - 1, INT32_MAX};
  static constexpr std::int64_t kKeptAsIs[kMaxWidth + 1] = {INT64_MIN, INT8_MIN, INT16_MIN, -(1 << 23), INT32_MIN};
  static const double kPowersOfTen[kMaxDecimals + 1];

  // Residual i of a block, little-endian, sign-extended.
  std::int64_t residual(const Block& block, std::size_t i) const {
    const unsigned char* p = residuals_.data() + block.offset + i * block.width;
    const auto byte = [p](int k) { return static_cast<std::uint32_t>(p[k]) << (8 * k); };
    switch (block.width) {
      case 1: return static_cast<std::int8_t>(p[0]);
      case 2: return static_cast<std::int16_t>(byte(0) | byte(1));
      case 3: return static_cast<std::int32_t>((byte(0) | byte(1) | byte(2)) << 8) >> 8;
      case 4: return static_cast<std::int32_t>(byte(0) | byte(1) | byte(2) | byte(3));
      default: return 0;
    }
  }
  void encode_pending();
  double kept_as_is(std::size_t j) const;

  std::vector<Block> blocks_;
  std::vector<unsigned char> residuals_;
  std::vector<double> plain_;
  std::vector<std::pair<std::size_t, double>> as_is_;  // (index, value), rising index
  double pending_[kBlock] = {};
  std::size_t pending_size_ = 0;
  std::uint8_t decimals_ = 0;  // of the last block: where the next one starts looking
};

}  // namespace tmls
