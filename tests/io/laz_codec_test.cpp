// Round trips of the LAZ codec pieces (src/tmls/io/laz): every value encoded is
// decoded back exactly, and damage is detected rather than read past.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <random>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"
#include "tmls/io/laz/byte14.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/laz/integer_compressor.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"
#include "tmls/io/laz/layered_chunk.hpp"
#include "tmls/io/laz/point14.hpp"
#include "tmls/io/laz/rgb14.hpp"
#include "tmls/io/laz/streaming_median.hpp"

namespace tmls::laz {
namespace {

// A run of one symbol coded at once gives the bytes of coding it symbol by symbol,
// across the model's updates and rescaling, for the first, a middle and the last symbol.
TEST(LazArithmeticCoder, RepeatedSymbolGivesTheBytesOfEachInTurn) {
  for (const std::uint32_t symbol : {0u, 7u, 255u}) {
    ArithmeticEncoder one_by_one, at_once;
    SymbolModel m1(256), m2(256);
    std::mt19937 rng(symbol);
    for (int round = 0; round < 40; ++round) {
      const std::uint32_t other = rng() % 256, run = rng() % 3000;
      one_by_one.encode_symbol(m1, other);
      at_once.encode_symbol(m2, other);
      for (std::uint32_t i = 0; i < run; ++i) one_by_one.encode_symbol(m1, symbol);
      at_once.encode_repeated(m2, symbol, run);
    }
    one_by_one.done();
    at_once.done();
    const auto a = one_by_one.bytes(), b = at_once.bytes();
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "symbol " << symbol;
  }
}

// Runs of zeros of up to six layers stepped together give each layer the bytes of its
// runs coded alone: runs of unequal lengths (one ends while others go on, some empty),
// across the models' updates, with another symbol between rounds.
TEST(LazArithmeticCoder, ZeroRunsTogetherGiveTheBytesOfEachAlone) {
  constexpr std::size_t kLayers = 6;
  std::mt19937 rng(11);
  for (std::size_t layers = 1; layers <= kLayers; ++layers) {
    std::array<ArithmeticEncoder, kLayers> alone, together;
    std::vector<SymbolModel> m_alone(kLayers, SymbolModel(256)), m_together(kLayers, SymbolModel(256));
    for (int round = 0; round < 12; ++round) {
      std::vector<ArithmeticEncoder::ZeroRun> runs;
      for (std::size_t k = 0; k < layers; ++k) {
        const std::uint32_t other = 1 + rng() % 255, run = rng() % 4 == 0 ? 0 : rng() % 5000;
        alone[k].encode_symbol(m_alone[k], other);
        together[k].encode_symbol(m_together[k], other);
        alone[k].encode_repeated(m_alone[k], 0, run);
        if (run > 0) runs.push_back({&together[k], &m_together[k], run});
      }
      ArithmeticEncoder::encode_zero_runs(runs.data(), runs.size());
    }
    for (std::size_t k = 0; k < layers; ++k) {
      alone[k].done();
      together[k].done();
      const auto a = alone[k].bytes(), b = together[k].bytes();
      EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << layers << " layers, layer " << k;
    }
  }
}

TEST(LazArithmeticCoder, SymbolsBitsAndRawValuesRoundTrip) {
  std::mt19937 rng(7);
  SymbolModel small_e(5), big_e(300);
  BitModel bit_e;
  ArithmeticEncoder enc;
  struct Op { int kind; std::uint32_t value, bits; };
  std::vector<Op> ops;
  for (int i = 0; i < 20000; ++i) {
    const int kind = static_cast<int>(rng() % 5);
    Op op{kind, 0, 0};
    switch (kind) {
      case 0: op.value = rng() % 3 == 0 ? static_cast<std::uint32_t>(rng() % 5) : 1u; enc.encode_symbol(small_e, op.value); break;
      case 1: op.value = std::min<std::uint32_t>(299, static_cast<std::uint32_t>(std::abs(std::normal_distribution<>(150, 20)(rng)))); enc.encode_symbol(big_e, op.value); break;
      case 2: op.value = rng() % 10 == 0; enc.encode_bit(bit_e, op.value); break;
      case 3: op.bits = 1 + rng() % 32; op.value = op.bits == 32 ? rng() : rng() & ((1u << op.bits) - 1); enc.write_bits(op.bits, op.value); break;
      default: op.value = rng(); enc.write_int(op.value); break;
    }
    ops.push_back(op);
  }
  enc.done();
  SymbolModel small_d(5, true), big_d(300, true);
  BitModel bit_d;
  ArithmeticDecoder dec;
  dec.start(enc.bytes());
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const Op& op = ops[i];
    std::uint32_t got = 0;
    switch (op.kind) {
      case 0: got = dec.decode_symbol(small_d); break;
      case 1: got = dec.decode_symbol(big_d); break;
      case 2: got = dec.decode_bit(bit_d); break;
      case 3: got = dec.read_bits(op.bits); break;
      default: got = dec.read_int(); break;
    }
    ASSERT_EQ(got, op.value) << "operation " << i << " kind " << op.kind;
  }
  EXPECT_EQ(dec.overrun(), 0u);
}

TEST(LazArithmeticCoder, ReadingPastTheEndIsCountedNotUndefined) {
  ArithmeticEncoder enc;
  SymbolModel m(256);
  for (int i = 0; i < 1000; ++i) enc.encode_symbol(m, static_cast<std::uint32_t>(i * 37 % 256));
  enc.done();
  std::vector<std::uint8_t> cut(enc.bytes().begin(), enc.bytes().begin() + enc.bytes().size() / 2);
  SymbolModel d(256, true);
  ArithmeticDecoder dec;
  dec.start(cut);
  for (int i = 0; i < 1000; ++i) dec.decode_symbol(d);
  EXPECT_GT(dec.overrun(), 0u);
}

TEST(LazIntegerCompressor, EveryWidthAndContextRoundTrips) {
  std::mt19937 rng(11);
  for (const std::uint32_t bits : {8u, 16u, 32u}) {
    IntegerCompressor ic(bits, 3);
    ArithmeticEncoder enc;
    std::vector<std::tuple<std::int32_t, std::int32_t, std::uint32_t>> values;
    const std::int64_t range = bits == 32 ? (std::int64_t{1} << 32) : (std::int64_t{1} << bits);
    auto in_range = [&](std::int64_t v) {
      if (bits == 32) return static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
      return static_cast<std::int32_t>(((v % range) + range) % range);
    };
    for (int i = 0; i < 20000; ++i) {
      const std::int32_t pred = in_range(static_cast<std::int64_t>(rng()));
      std::int32_t real;
      switch (i % 4) {
        case 0: real = pred; break;
        case 1: real = in_range(static_cast<std::int64_t>(pred) + static_cast<int>(rng() % 64) - 32); break;
        case 2: real = in_range(static_cast<std::int64_t>(rng())); break;
        default: real = bits == 32 ? (i % 8 == 3 ? std::numeric_limits<std::int32_t>::min() : std::numeric_limits<std::int32_t>::max())
                                   : in_range(range - 1);
      }
      const std::uint32_t ctx = rng() % 3;
      values.emplace_back(pred, real, ctx);
      ic.compress(enc, pred, real, ctx);
    }
    enc.done();
    IntegerDecompressor id(bits, 3);
    ArithmeticDecoder dec;
    dec.start(enc.bytes());
    for (std::size_t i = 0; i < values.size(); ++i) {
      const auto [pred, real, ctx] = values[i];
      ASSERT_EQ(id.decompress(dec, pred, ctx), real) << bits << " bits, value " << i;
    }
    EXPECT_EQ(dec.overrun(), 0u);
  }
}

// The running median against its definition: five values kept sorted, the largest
// (or the smallest) dropped, the new one inserted, the side switched when the new
// value lands at or beyond the median.
TEST(LazStreamingMedian, MatchesItsDefinition) {
  std::mt19937 rng(3);
  for (const std::int32_t spread : {3, 1000, std::numeric_limits<std::int32_t>::max()}) {
    StreamingMedian5 median;
    std::array<std::int32_t, 5> v{};
    bool high = true;
    for (int i = 0; i < 20000; ++i) {
      const auto x = static_cast<std::int32_t>(static_cast<std::int64_t>(rng() % (2 * static_cast<std::uint64_t>(spread) + 1)) - spread);
      const bool switch_side = high ? !(x < v[2]) : !(v[2] < x);
      if (high) v[4] = x;
      else v[0] = x;
      std::sort(v.begin(), v.end());
      if (switch_side) high = !high;
      median.add(x);
      ASSERT_EQ(median.get(), v[2]) << "spread " << spread << ", value " << i;
    }
  }
}

TEST(LazChunkTable, FixedAndVariableRoundTrip) {
  std::vector<ChunkEntry> chunks;
  for (int k = 0; k < 100; ++k) chunks.push_back({static_cast<std::uint64_t>(50000 - k * 3), static_cast<std::uint64_t>(600000 + k * 1013)});
  for (const bool variable : {false, true}) {
    const auto bytes = serialize_chunk_table(chunks, variable);
    const auto back = parse_chunk_table(bytes, variable, 1000);
    ASSERT_EQ(back.size(), chunks.size());
    for (std::size_t k = 0; k < chunks.size(); ++k) {
      EXPECT_EQ(back[k].byte_count, chunks[k].byte_count);
      if (variable) {
        EXPECT_EQ(back[k].point_count, chunks[k].point_count);
      }
    }
    EXPECT_THROW(parse_chunk_table(bytes, variable, 99), std::invalid_argument);
    EXPECT_THROW(parse_chunk_table(std::span(bytes).first(bytes.size() / 3), variable, 1000), std::invalid_argument);
  }
}

TEST(LazVlr, SerializeParseRoundTrip) {
  const LaszipVlr v = LaszipVlr::for_format(6, 8);
  const auto bytes = v.serialize();
  ASSERT_EQ(bytes.size(), 34u + 12u);
  const LaszipVlr back = LaszipVlr::parse(bytes);
  EXPECT_EQ(back.compressor, Compressor::kLayeredChunked);
  EXPECT_EQ(back.chunk_size, kDefaultChunkSize);
  ASSERT_EQ(back.items.size(), 2u);
  EXPECT_EQ(back.items[0].type, ItemType::kPoint14);
  EXPECT_EQ(back.items[1].type, ItemType::kByte14);
  EXPECT_EQ(back.items[1].size, 8);
  EXPECT_EQ(back.record_length(), 38u);
  EXPECT_THROW(LaszipVlr::parse(std::span(bytes).first(40)), std::invalid_argument);
}

// Records of format 6 + 8 extra bytes like a profile scanner's, with the awkward cases
// mixed in: several scanner channels and returns, time jumps beyond 32-bit differences,
// repeated times, and every field changing now and then.
std::vector<std::uint8_t> synthetic_records(std::size_t n, std::uint32_t seed, bool awkward) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> out(n * 38);
  double t = 3.0e5;
  for (std::size_t i = 0; i < n; ++i) {
    Point14 p;
    const double a = static_cast<double>(i % 1000) * 2 * 3.14159265 / 1000.0;
    p.x = static_cast<std::int32_t>(30000 * std::cos(a)) + static_cast<std::int32_t>(i / 1000) * 50 + static_cast<int>(rng() % 5);
    p.y = static_cast<std::int32_t>(2000000 + i / 1000 * 3);
    p.z = static_cast<std::int32_t>(30000 * std::sin(a)) + static_cast<int>(rng() % 5);
    p.intensity = static_cast<std::uint16_t>(1000 + rng() % 200);
    p.return_number = p.number_of_returns = 1;
    p.scan_angle = static_cast<std::int16_t>(static_cast<int>(i % 1000) * 60 - 30000);
    t += 1.0 / 1e6;
    double time = t;
    if (awkward) {
      if (i % 97 == 5) { p.number_of_returns = static_cast<std::uint8_t>(1 + rng() % 15); p.return_number = static_cast<std::uint8_t>(rng() % 16); }
      if (i % 53 == 0) p.scanner_channel = static_cast<std::uint8_t>(rng() % 4);
      if (i % 31 == 0) p.classification = static_cast<std::uint8_t>(rng() % 256);
      if (i % 37 == 0) { p.classification_flags = rng() % 16; p.scan_direction = rng() % 2; p.edge_of_flight_line = rng() % 2; }
      if (i % 41 == 0) p.user_data = static_cast<std::uint8_t>(rng());
      if (i % 43 == 0) p.point_source_id = static_cast<std::uint16_t>(rng());
      if (i % 211 == 7) time = 1e9 * (rng() % 7);   // another time sequence
      if (i % 5 == 1) time = t - 1.0 / 1e6;          // repeated time
      if (i % 401 == 9) time = std::numeric_limits<double>::quiet_NaN();
    }
    std::memcpy(&p.gps_time_bits, &time, 8);
    p.pack(&out[i * 38]);
    const double chainage = 1234.5 + static_cast<double>(i / 1000) * 0.005;
    std::memcpy(&out[i * 38 + 30], &chainage, 8);
  }
  return out;
}

std::vector<std::uint8_t> decode_chunk(const std::vector<std::uint8_t>& chunk, std::size_t n) {
  LayeredChunkDecoder dec(LaszipVlr::for_format(6, 8));
  dec.start(chunk, n);
  std::vector<std::uint8_t> out(n * 38);
  for (std::size_t i = 0; i < n; ++i) dec.next(&out[i * 38]);
  dec.check_end();
  return out;
}

TEST(LazLayeredChunk, Format6WithExtraBytesRoundTrips) {
  for (const bool awkward : {false, true}) {
    const std::size_t n = 20000;
    const auto records = synthetic_records(n, 3, awkward);
    LayeredChunkEncoder enc(8);
    for (std::size_t i = 0; i < n; ++i) enc.add(&records[i * 38]);
    std::vector<std::uint8_t> chunk;
    enc.finish(chunk);
    const auto back = decode_chunk(chunk, n);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(std::memcmp(&back[i * 38], &records[i * 38], 38), 0) << "record " << i << (awkward ? " (awkward)" : "");
    }
    if (!awkward) {
      EXPECT_LT(chunk.size(), records.size() / 4) << "a regular scan compresses under 25 %";
    }
  }
}

// A chunk of one scanner channel is coded layer by layer; the bytes must be those of
// coding it point by point (the order the format defines), field changes, returns,
// repeated times and time jumps included.
TEST(LazPoint14, LayerByLayerGivesThePointByPointBytes) {
  for (const bool awkward : {false, true}) {
    const std::size_t n = 5000;
    auto records = synthetic_records(n, 11, awkward);
    for (std::size_t i = 0; i < n; ++i) records[i * 38 + 15] = static_cast<std::uint8_t>((records[i * 38 + 15] & 0xCF) | (2u << 4));
    Point14Encoder by_point, by_layer;
    unsigned context = 0;
    by_point.init(records.data(), context);
    ASSERT_EQ(context, 2u);
    for (std::size_t i = 1; i < n; ++i) {
      unsigned c = 0;
      by_point.encode(&records[i * 38], c);
    }
    by_layer.init(records.data(), context);
    by_layer.encode_single_channel(records.data(), n, 38);
    by_point.done();
    by_layer.done();
    ASSERT_EQ(by_layer.layer_sizes(), by_point.layer_sizes()) << (awkward ? "awkward" : "regular");
    for (std::size_t k = 0; k < kPoint14Layers; ++k) {
      const auto a = by_layer.layer(k), b = by_point.layer(k);
      EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "layer " << k << (awkward ? " (awkward)" : "");
    }
  }
}

// The extra bytes of a one-channel chunk given at once give the bytes of giving them
// point by point: runs of equal bytes, changes of one byte or several, and a first
// point of channel 2 (its models give way to those of context 0).
TEST(LazByte14, PointsAtOnceGiveThePointByPointBytes) {
  for (const std::size_t count : {std::size_t{8}, std::size_t{3}}) {
    const std::size_t n = 6000, stride = 40;
    std::vector<std::uint8_t> bytes(n * stride);
    std::mt19937 rng(static_cast<unsigned>(count));
    double chainage = 1234.5;
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 700 == 0) chainage += 0.005;
      std::memcpy(&bytes[i * stride], &chainage, count);
      if (rng() % 300 == 0) bytes[i * stride + rng() % count] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    }
    for (const unsigned first_context : {0u, 2u}) {
      Byte14Encoder by_point(count), at_once(count);
      by_point.init(bytes.data(), first_context);
      at_once.init(bytes.data(), first_context);
      for (std::size_t i = 1; i < n; ++i) by_point.encode(&bytes[i * stride], 0);
      at_once.encode_points(&bytes[stride], n - 1, stride);
      by_point.done();
      at_once.done();
      for (std::size_t k = 0; k < count; ++k) {
        ASSERT_EQ(by_point.layer_size(k), at_once.layer_size(k)) << count << " bytes, layer " << k;
        const auto a = by_point.layer(k), b = at_once.layer(k);
        EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << count << " bytes, layer " << k;
      }
    }
  }
}

TEST(LazLayeredChunk, SingleAndTwoPointChunksRoundTrip) {
  const auto records = synthetic_records(2, 5, true);
  for (std::size_t n : {1u, 2u}) {
    LayeredChunkEncoder enc(8);
    for (std::size_t i = 0; i < n; ++i) enc.add(&records[i * 38]);
    std::vector<std::uint8_t> chunk;
    enc.finish(chunk);
    EXPECT_EQ(decode_chunk(chunk, n), std::vector<std::uint8_t>(records.begin(), records.begin() + static_cast<long>(n * 38)));
  }
}

TEST(LazLayeredChunk, DamageIsReportedNotReadPast) {
  const std::size_t n = 5000;
  const auto records = synthetic_records(n, 9, false);
  LayeredChunkEncoder enc(8);
  for (std::size_t i = 0; i < n; ++i) enc.add(&records[i * 38]);
  std::vector<std::uint8_t> chunk;
  enc.finish(chunk);
  LayeredChunkDecoder dec(LaszipVlr::for_format(6, 8));
  // Truncated: the layer sizes no longer fit.
  EXPECT_THROW(dec.start(std::span(chunk).first(chunk.size() - 10), n), std::invalid_argument);
  // Wrong count.
  EXPECT_THROW(dec.start(chunk, n - 1), std::invalid_argument);
  // A layer size moved from one layer to the next: the X/Y layer is cut short.
  std::vector<std::uint8_t> moved = chunk;
  std::uint32_t s0, s1;
  std::memcpy(&s0, &moved[38 + 4], 4);
  std::memcpy(&s1, &moved[38 + 8], 4);
  const std::uint32_t d = s0 / 2;
  s0 -= d;
  s1 += d;
  std::memcpy(&moved[38 + 4], &s0, 4);
  std::memcpy(&moved[38 + 8], &s1, 4);
  std::vector<std::uint8_t> out(38);
  dec.start(moved, n);
  for (std::size_t i = 0; i < n; ++i) dec.next(out.data());
  EXPECT_THROW(dec.check_end(), std::invalid_argument);
}

TEST(LazRgb14, ColourAndNearInfraredRoundTrip) {
  std::mt19937 rng(5);
  const std::size_t n = 5000;
  std::vector<std::uint8_t> fields(n * 8);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint16_t v[4];
    const std::uint16_t grey = static_cast<std::uint16_t>(rng() % 65536);
    v[0] = grey;
    v[1] = i % 3 == 0 ? grey : static_cast<std::uint16_t>(rng());
    v[2] = i % 5 == 0 ? grey : static_cast<std::uint16_t>(grey + rng() % 300);
    v[3] = i % 7 == 0 ? 0 : static_cast<std::uint16_t>(rng());
    std::memcpy(&fields[i * 8], v, 8);
  }
  Rgb14Encoder enc(true);
  enc.init(&fields[0], 0);
  for (std::size_t i = 1; i < n; ++i) enc.encode(&fields[i * 8], static_cast<unsigned>(i / 1000 % 4));
  enc.done();
  Rgb14Decoder dec(true, 3);
  std::vector<std::uint8_t> out(8);
  dec.init(&fields[0], 0);
  dec.start_layers({enc.layer(0), enc.layer(1)});
  for (std::size_t i = 1; i < n; ++i) {
    dec.decode(out.data(), static_cast<unsigned>(i / 1000 % 4));
    ASSERT_EQ(std::memcmp(out.data(), &fields[i * 8], 8), 0) << "point " << i;
  }
  EXPECT_EQ(dec.overrun(), 0u);
}

}  // namespace
}  // namespace tmls::laz
