// The COPC writer (io/copc/): a survey's tiles written as one COPC file and read back
// node by node with the LAZ chunk decoder, against the points that went into the
// tiles: every point in exactly one node and inside its cube, the hierarchy's offsets,
// sizes and counts those of the chunks, one point per grid cell in the nodes that
// have children; the same bytes from LAS and LAZ tiles and from a second run; bad
// tiles refused. The npm package copc reads the same file in
// tests/cli/io_copc_survey.sh.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <map>
#include <set>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/copc/copc_records.hpp"
#include "tmls/io/copc/copc_writer.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/laz/chunk_decoder.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using bytes::get;

constexpr double kScale = 0.0001;

// A tunnel lining: a tube of radius 2.7 m along the grid's north (E 500000 / N
// 4400000), scanned profile by profile, cut into `tiles` tiles of chainage.
std::vector<LasPoint> tunnel_points(std::size_t n) {
  std::vector<LasPoint> points(n);
  const std::size_t per_profile = 500;
  for (std::size_t i = 0; i < n; ++i) {
    const double profile = static_cast<double>(i / per_profile);
    const double angle = 2.0 * M_PI * static_cast<double>(i % per_profile) / per_profile + 0.01 * profile;
    const double chainage = 0.2 * profile;
    const double radius = 2.7 + 0.002 * std::sin(17.0 * angle + profile);
    LasPoint& p = points[i];
    p.x = 500123.25 + radius * std::cos(angle) + 0.01 * std::sin(0.05 * chainage);
    p.y = 4400456.5 + chainage;
    p.z = 52.0 + radius * std::sin(angle);
    p.gps_time = 100.0 + 2.5e-5 * static_cast<double>(i);  // unique: identifies the point
    p.intensity = static_cast<std::uint16_t>((i * 7919) % 65536);
    p.scan_angle_deg = static_cast<float>(std::fmod(0.72 * static_cast<double>(i % per_profile), 360.0) - 180.0);
    p.return_number = 1;
    p.number_of_returns = 1;
    p.chainage_m = chainage;
  }
  return points;
}

const std::string kWkt = "LOCAL_CS[\"tmls test grid\",UNIT[\"metre\",1]]";

// The tiles of an output folder: cloud/K0+000.las ... of 10 m each.
void write_tiles(const fs::path& run_dir, const std::vector<LasPoint>& points, bool laz) {
  fs::create_directories(run_dir / "cloud");
  std::map<int, std::vector<LasPoint>> tiles;
  for (const LasPoint& p : points) tiles[static_cast<int>(std::floor(p.chainage_m / 10.0))].push_back(p);
  for (const auto& [k, tile] : tiles) {
    LasWriterOptions options;
    options.wkt = kWkt;
    options.chainage_extra_bytes = true;
    options.laz = laz;
    LasWriter writer(run_dir / "cloud" / fmt::format("K0+{:03d}.{}", 10 * k, laz ? "laz" : "las"), options);
    writer.write(tile);
    writer.close();
  }
}

struct DecodedNode {
  copc::HierarchyEntry entry;
  std::vector<LasPoint> points;
};

struct CopcFile {
  LasHeader header;
  copc::CopcInfo info;
  std::vector<copc::HierarchyEntry> entries;
  std::vector<DecodedNode> nodes;
  std::uint64_t chunk_table_at = 0;
};

// Reads a COPC file as a reader that knows COPC 1.0 would: the info VLR at byte 375,
// the hierarchy page it points to, each node's chunk decoded on its own.
CopcFile read_copc(const fs::path& path) {
  const std::vector<std::uint8_t> file = test::read_bytes(path);
  CopcFile c;
  c.header = LasHeader::parse({file.data(), std::min<std::size_t>(file.size(), las_hdr::kSize14)}, file.size(), path.string());
  c.header.validate(file.size(), path.string(), true);
  // The info VLR first: "copc" at byte 377, record 1 at byte 393.
  const LasRecordHeader first = LasRecordHeader::parse({file.data() + 375, las_vlr::kHeaderSize}, false);
  EXPECT_TRUE(first.is(copc::kCopcUserId, copc::kInfoRecordId));
  EXPECT_EQ(first.length, copc::kInfoSize);
  c.info = copc::CopcInfo::parse({file.data() + 375 + las_vlr::kHeaderSize, copc::kInfoSize});

  laz::LaszipVlr laszip;
  std::size_t at = c.header.header_size;
  bool have_laszip = false;
  for (std::uint32_t v = 0; v < c.header.vlr_count; ++v) {
    const LasRecordHeader r = LasRecordHeader::parse({file.data() + at, las_vlr::kHeaderSize}, false);
    if (r.is(laz::kLaszipUserId, laz::kLaszipRecordId)) {
      laszip = laz::LaszipVlr::parse({file.data() + at + las_vlr::kHeaderSize, r.length});
      have_laszip = true;
    }
    at += las_vlr::kHeaderSize + r.length;
  }
  EXPECT_EQ(at, c.header.offset_to_point_data);
  EXPECT_TRUE(have_laszip);
  EXPECT_TRUE(laszip.variable_chunks());
  c.chunk_table_at = get<std::uint64_t>(file.data() + c.header.offset_to_point_data);

  // The hierarchy EVLR, the only one, and the page the info VLR points to.
  EXPECT_EQ(c.header.evlr_count, 1u);
  const LasRecordHeader h = LasRecordHeader::parse({file.data() + c.header.evlr_start, las_evlr::kHeaderSize}, true);
  EXPECT_TRUE(h.is(copc::kCopcUserId, copc::kHierarchyRecordId));
  EXPECT_EQ(c.info.root_hierarchy_offset, c.header.evlr_start + las_evlr::kHeaderSize);
  EXPECT_EQ(c.info.root_hierarchy_size, h.length);
  EXPECT_EQ(c.info.root_hierarchy_offset + c.info.root_hierarchy_size, file.size());
  c.entries = copc::parse_hierarchy_page({file.data() + c.info.root_hierarchy_offset, c.info.root_hierarchy_size});

  const auto decoder = laz::make_chunk_decoder(laszip);
  std::vector<std::uint8_t> record(c.header.point_record_length);
  for (const copc::HierarchyEntry& e : c.entries) {
    DecodedNode node{e, {}};
    if (e.point_count > 0) {
      decoder->start({file.data() + e.offset, static_cast<std::size_t>(e.byte_size)}, static_cast<std::uint64_t>(e.point_count));
      for (std::int32_t i = 0; i < e.point_count; ++i) {
        decoder->next(record.data());
        const std::uint8_t* r = record.data();
        LasPoint p;
        p.x = get<std::int32_t>(r + 0) * c.header.scale.x() + c.header.offset.x();
        p.y = get<std::int32_t>(r + 4) * c.header.scale.y() + c.header.offset.y();
        p.z = get<std::int32_t>(r + 8) * c.header.scale.z() + c.header.offset.z();
        p.intensity = get<std::uint16_t>(r + 12);
        p.return_number = r[14] & 0x0F;
        p.scan_angle_deg = static_cast<float>(get<std::int16_t>(r + 18) * 0.006);
        p.gps_time = get<double>(r + 22);
        p.chainage_m = get<double>(r + 30);
        node.points.push_back(p);
      }
      decoder->check_end();
    }
    c.nodes.push_back(std::move(node));
  }
  return c;
}

// The properties every COPC file of `points` must have.
void check_copc(const CopcFile& c, const std::vector<LasPoint>& points, const copc::CopcOptions& options) {
  const LasHeader& h = c.header;
  EXPECT_EQ(h.version_major, 1);
  EXPECT_EQ(h.version_minor, 4);
  EXPECT_EQ(h.point_format, 6);
  EXPECT_TRUE(h.compressed);
  EXPECT_EQ(h.point_record_length, 38);
  EXPECT_EQ(h.point_count, points.size());
  EXPECT_EQ(h.points_by_return[0], points.size());

  // Bounds and GPS times of the points, as stored.
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  double t0 = 1e300, t1 = -1e300;
  for (const LasPoint& p : points) {
    lo = lo.cwiseMin(Vec3(p.x, p.y, p.z));
    hi = hi.cwiseMax(Vec3(p.x, p.y, p.z));
    t0 = std::min(t0, p.gps_time);
    t1 = std::max(t1, p.gps_time);
  }
  EXPECT_LT((h.min - lo).cwiseAbs().maxCoeff(), 0.5 * kScale + 1e-9);
  EXPECT_LT((h.max - hi).cwiseAbs().maxCoeff(), 0.5 * kScale + 1e-9);
  EXPECT_EQ(c.info.gps_time_min, t0);
  EXPECT_EQ(c.info.gps_time_max, t1);
  // The cube holds the bounds; the spacing is its side over 128.
  const Vec3 center(c.info.center_x, c.info.center_y, c.info.center_z);
  // (The cube is of the stored coordinates, within half a unit of the points'.)
  EXPECT_LE((center - Vec3::Constant(c.info.halfsize) - lo).maxCoeff(), 0.5 * kScale + 1e-9);
  EXPECT_GE((center + Vec3::Constant(c.info.halfsize) - hi).minCoeff(), -0.5 * kScale - 1e-9);
  EXPECT_DOUBLE_EQ(c.info.spacing, 2.0 * c.info.halfsize / 128.0);

  // The chunks lie back to back from the point data to the chunk table, each named by
  // exactly one entry; the counts add up to the header's.
  std::vector<copc::HierarchyEntry> by_offset = c.entries;
  std::sort(by_offset.begin(), by_offset.end(), [](const auto& a, const auto& b) { return a.offset < b.offset; });
  std::uint64_t expect_at = h.offset_to_point_data + 8, total = 0;
  std::set<copc::VoxelKey> keys;
  for (const copc::HierarchyEntry& e : by_offset) {
    EXPECT_GT(e.point_count, 0);
    EXPECT_EQ(e.offset, expect_at);
    expect_at = e.offset + static_cast<std::uint64_t>(e.byte_size);
    total += static_cast<std::uint64_t>(e.point_count);
    EXPECT_TRUE(keys.insert(e.key).second) << "key twice";
  }
  EXPECT_EQ(expect_at, c.chunk_table_at);
  EXPECT_EQ(total, points.size());
  // Every node's parent is in the hierarchy: a reader walks down from the root.
  EXPECT_TRUE(keys.count(copc::VoxelKey{}));
  for (const copc::VoxelKey& k : keys) {
    if (k.level == 0) continue;
    EXPECT_TRUE(keys.count(copc::VoxelKey{k.level - 1, k.x / 2, k.y / 2, k.z / 2})) << k.level << "-" << k.x;
  }

  // Each point inside its node's cube; in a node with children, one point per cell;
  // a leaf holds at most max_node_points.
  std::map<double, const LasPoint*> by_time;
  for (const DecodedNode& node : c.nodes) {
    const copc::VoxelKey& k = node.entry.key;
    const double side = 2.0 * c.info.halfsize / std::ldexp(1.0, k.level);
    const Vec3 node_lo = center - Vec3::Constant(c.info.halfsize) + side * Vec3(k.x, k.y, k.z);
    const bool has_children = keys.count(k.child(0, 0, 0)) || keys.count(k.child(1, 0, 0)) ||
                              keys.count(k.child(0, 1, 0)) || keys.count(k.child(1, 1, 0)) ||
                              keys.count(k.child(0, 0, 1)) || keys.count(k.child(1, 0, 1)) ||
                              keys.count(k.child(0, 1, 1)) || keys.count(k.child(1, 1, 1));
    if (!has_children) {
      EXPECT_LE(node.points.size(), options.max_node_points);
    }
    std::set<std::array<std::int64_t, 3>> cells;
    const double cell = side / 128.0;
    for (const LasPoint& p : node.points) {
      const Vec3 q(p.x, p.y, p.z);
      ASSERT_GE((q - node_lo).minCoeff(), -kScale) << "node " << k.level << "-" << k.x << "-" << k.y << "-" << k.z;
      ASSERT_LE((q - node_lo).maxCoeff(), side + kScale) << "node " << k.level << "-" << k.x << "-" << k.y << "-" << k.z;
      if (has_children) {
        const Vec3 u = (q - node_lo) / cell;
        // Points within a unit of a cell's face may fall either side: skip those.
        const Vec3 frac = u - u.array().floor().matrix();
        if ((frac.array() > 1e-6).all() && (frac.array() < 1 - 1e-6).all()) {
          EXPECT_TRUE(cells.insert({static_cast<std::int64_t>(u.x()), static_cast<std::int64_t>(u.y()),
                                    static_cast<std::int64_t>(u.z())}).second)
              << "two points in one cell of node " << k.level << "-" << k.x << "-" << k.y << "-" << k.z;
        }
      }
      EXPECT_TRUE(by_time.emplace(p.gps_time, &p).second) << "a point in two nodes";
    }
  }
  // Exactly the points of the tiles.
  ASSERT_EQ(by_time.size(), points.size());
  for (const LasPoint& p : points) {
    const auto it = by_time.find(p.gps_time);
    ASSERT_NE(it, by_time.end()) << "point at " << p.gps_time << " missing";
    const LasPoint& q = *it->second;
    ASSERT_LT(std::max({std::abs(q.x - p.x), std::abs(q.y - p.y), std::abs(q.z - p.z)}), 0.5 * kScale + 1e-9);
    ASSERT_EQ(q.intensity, p.intensity);
    ASSERT_EQ(q.chainage_m, p.chainage_m);
    ASSERT_NEAR(q.scan_angle_deg, p.scan_angle_deg, 0.0031);
  }
}

TEST(CopcWriter, EveryPointInOneNodeInsideItsCubeWithTheHierarchyRight) {
  test::ScratchDir dir;
  const auto points = tunnel_points(150000);
  write_tiles(dir.path(), points, false);
  const auto tiles = copc::find_cloud_tiles(dir.path());
  EXPECT_EQ(tiles.size(), 6u);  // 60 m in tiles of 10 m
  // In memory: 150 000 points, more than a node keeps.
  copc::CopcOptions options;
  const copc::CopcSummary s = copc::write_copc(tiles, dir / "cloud.copc.laz", options);
  EXPECT_EQ(s.passes, 0u);
  EXPECT_GE(s.depth, 1);
  EXPECT_EQ(s.points, points.size());
  const CopcFile c = read_copc(dir / "cloud.copc.laz");
  EXPECT_EQ(c.entries.size(), s.nodes);
  EXPECT_EQ(s.bytes, fs::file_size(dir / "cloud.copc.laz"));
  check_copc(c, points, options);

  // The project's own LAZ reader reads it as a LAZ file of variable chunks.
  LasReader reader(dir / "cloud.copc.laz");
  EXPECT_EQ(reader.header().wkt, kWkt);
  EXPECT_TRUE(reader.header().has_chainage);
  std::vector<LasPoint> got;
  std::uint64_t n = 0;
  while (reader.read(got) > 0) n += got.size();
  EXPECT_EQ(n, points.size());
}

TEST(CopcWriter, StreamingPassesOverTheScratchFileGiveAValidTree) {
  test::ScratchDir dir;
  const auto points = tunnel_points(60000);
  write_tiles(dir.path(), points, false);
  // Small limits: the root and the subtrees above 5000 points are split by passes
  // over the scratch file, a level at a time.
  copc::CopcOptions options;
  options.max_node_points = 2000;
  options.memory_points = 5000;
  options.pass_levels = 1;
  const auto tiles = copc::find_cloud_tiles(dir.path());
  const copc::CopcSummary s = copc::write_copc(tiles, dir / "a.copc.laz", options);
  EXPECT_GE(s.passes, 2u);
  EXPECT_GT(s.scratch_bytes, 0u);
  check_copc(read_copc(dir / "a.copc.laz"), points, options);
  // No scratch file left beside the output.
  for (const auto& e : fs::directory_iterator(dir.path())) EXPECT_EQ(e.path().string().find("scratch"), std::string::npos);

  // The same tiles, the same bytes; and from the LAZ tiles of the same points too.
  copc::write_copc(tiles, dir / "b.copc.laz", options);
  EXPECT_EQ(test::read_bytes(dir / "a.copc.laz"), test::read_bytes(dir / "b.copc.laz"));
  write_tiles(dir / "laz", points, true);
  copc::write_copc(copc::find_cloud_tiles(dir / "laz"), dir / "c.copc.laz", options);
  EXPECT_EQ(test::read_bytes(dir / "a.copc.laz"), test::read_bytes(dir / "c.copc.laz"));
}

TEST(CopcWriter, FewPointsMakeOneRootNode) {
  test::ScratchDir dir;
  const auto points = tunnel_points(1200);
  write_tiles(dir.path(), points, false);
  const copc::CopcSummary s = copc::write_copc(copc::find_cloud_tiles(dir.path()), dir / "one.copc.laz");
  EXPECT_EQ(s.nodes, 1u);
  const CopcFile c = read_copc(dir / "one.copc.laz");
  ASSERT_EQ(c.entries.size(), 1u);
  EXPECT_EQ(c.entries[0].key, copc::VoxelKey{});
  check_copc(c, points, {});
}

TEST(CopcWriter, RecordsRoundTrip) {
  copc::CopcInfo info;
  info.center_x = 1.5, info.center_y = -2.25, info.center_z = 3.0, info.halfsize = 128.0, info.spacing = 2.0;
  info.root_hierarchy_offset = 123456789012ull, info.root_hierarchy_size = 64, info.gps_time_min = 1.25;
  info.gps_time_max = 9.5;
  const auto bytes = info.serialize();
  ASSERT_EQ(bytes.size(), 160u);
  const copc::CopcInfo back = copc::CopcInfo::parse(bytes);
  EXPECT_EQ(back.center_y, -2.25);
  EXPECT_EQ(back.root_hierarchy_offset, 123456789012ull);
  EXPECT_EQ(back.gps_time_max, 9.5);
  auto bad = bytes;
  bad[100] = 1;  // reserved
  EXPECT_THROW(copc::CopcInfo::parse(bad), std::invalid_argument);

  const std::vector<copc::HierarchyEntry> entries = {{{0, 0, 0, 0}, 1000, 500, 42}, {{1, 1, 0, 1}, 7, 64, -1}};
  const auto page = copc::serialize_hierarchy_page(entries);
  ASSERT_EQ(page.size(), 64u);
  const auto parsed = copc::parse_hierarchy_page(page);
  EXPECT_EQ(parsed[1].key, (copc::VoxelKey{1, 1, 0, 1}));
  EXPECT_EQ(parsed[1].point_count, -1);
  EXPECT_EQ(parsed[0].offset, 1000u);
  EXPECT_THROW(copc::parse_hierarchy_page(std::span(page).first(40)), std::invalid_argument);
}

TEST(CopcWriter, BadTilesAreInputErrorsNamingTheTile) {
  test::ScratchDir dir;
  EXPECT_THROW(copc::find_cloud_tiles(dir.path()), InputError);  // no cloud/
  fs::create_directories(dir / "cloud");
  EXPECT_THROW(copc::find_cloud_tiles(dir.path()), InputError);  // no tile
  const auto points = tunnel_points(3000);
  write_tiles(dir.path(), points, false);
  // One tile without the chainage extra bytes.
  {
    LasWriterOptions options;
    options.wkt = kWkt;
    LasWriter writer(dir / "cloud" / "K0+100.las", options);
    writer.write(points);
    writer.close();
  }
  try {
    copc::write_copc(copc::find_cloud_tiles(dir.path()), dir / "x.copc.laz");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("K0+100.las"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("chainage"), std::string::npos) << e.what();
  }
  fs::remove(dir / "cloud" / "K0+100.las");
  // A truncated tile.
  const fs::path tile = dir / "cloud" / "K0+000.las";
  fs::resize_file(tile, fs::file_size(tile) - 100);
  try {
    copc::write_copc(copc::find_cloud_tiles(dir.path()), dir / "x.copc.laz");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("K0+000.las"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "x.copc.laz"));
  // The same tile as LAS and as LAZ.
  test::write_text(dir / "cloud" / "K0+000.laz", "x");
  EXPECT_THROW(copc::find_cloud_tiles(dir.path()), InputError);
}

// Tiles for the independent reader test (tests/cli/io_copc_survey.sh, the npm package
// copc): with TMLS_COPC_EXPORT_DIR set, an output folder's cloud/ is left there.
TEST(CopcIndependentReader, ExportTiles) {
  test::ScratchDir scratch;
  const char* env = std::getenv("TMLS_COPC_EXPORT_DIR");
  const fs::path dir = env && *env ? fs::path(env) : scratch.path();
  const auto points = tunnel_points(150000);
  write_tiles(dir, points, false);
  EXPECT_EQ(copc::find_cloud_tiles(dir).size(), 6u);  // 60 m in tiles of 10 m
}

}  // namespace
}  // namespace tmls
