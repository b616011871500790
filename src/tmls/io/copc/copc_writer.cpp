// COPC writer (copc_writer.hpp; COPC 1.0 and docs/formats.md#copc).
#include "tmls/io/copc/copc_writer.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>

#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/byte_order.hpp"
#include "tmls/io/copc/copc_records.hpp"
#include "tmls/io/copc/record_spill.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/las_record.hpp"
#include "tmls/io/laz/chunk_encoder.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"

namespace tmls::copc {
namespace {

namespace fs = std::filesystem;
using bytes::get;
using bytes::put;

using las_record::kFormat6Length;
constexpr double kLasIntLimit = 2147483647.0;

// What the tiles say about the cloud as a whole (their headers only).
struct TileSet {
  std::vector<fs::path> files;
  std::uint64_t points = 0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 scale = Vec3::Constant(std::numeric_limits<double>::infinity());
  std::string wkt;
  bool chainage = false;
  bool adjusted_standard_gps_time = false;
  std::uint16_t creation_day = 0, creation_year = 0;
};

TileSet inspect_tiles(std::span<const fs::path> files) {
  TileSet set;
  set.files.assign(files.begin(), files.end());
  for (std::size_t i = 0; i < files.size(); ++i) {
    const LasReader reader(files[i]);
    const LasHeaderInfo& h = reader.header();
    const std::string name = files[i].string();
    if (i == 0) {
      set.wkt = h.wkt;
      set.chainage = h.has_chainage;
      set.adjusted_standard_gps_time = h.adjusted_standard_gps_time();
      set.creation_day = h.creation_day;
      set.creation_year = h.creation_year;
    } else {
      const std::string first = files[0].string();
      if (h.wkt != set.wkt) throw InputError(name, 0, "", fmt::format("its CRS (WKT VLR) differs from {}'s", first));
      if (h.has_chainage != set.chainage) {
        throw InputError(name, 0, "", fmt::format("it {} the chainage extra bytes and {} {}", h.has_chainage ? "has" : "lacks",
                                                  first, set.chainage ? "has" : "lacks"));
      }
      if (h.adjusted_standard_gps_time() != set.adjusted_standard_gps_time) {
        throw InputError(name, 0, "", fmt::format("its GPS times are {} and {}'s {} (global encoding bit 0)",
                                                  h.adjusted_standard_gps_time() ? "adjusted standard time" : "week time",
                                                  first, set.adjusted_standard_gps_time ? "adjusted standard time" : "week time"));
      }
    }
    set.scale = set.scale.cwiseMin(h.scale);
    if (h.point_count == 0) continue;
    set.points += h.point_count;
    set.lo = set.lo.cwiseMin(h.min);
    set.hi = set.hi.cwiseMax(h.max);
  }
  if (set.points == 0) {
    throw InputError(files.empty() ? std::string("(no tiles)") : files[0].string(), 0, "", "the tiles hold no points");
  }
  return set;
}

// The running totals the header needs.
struct CloudTotals {
  std::uint64_t count = 0;
  std::array<std::uint64_t, 15> by_return{};
  std::array<std::int32_t, 3> lo{std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max(),
                                 std::numeric_limits<std::int32_t>::max()};
  std::array<std::int32_t, 3> hi{std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min(),
                                 std::numeric_limits<std::int32_t>::min()};
  double gps_min = std::numeric_limits<double>::infinity();
  double gps_max = -std::numeric_limits<double>::infinity();
};

using RecordSink = std::function<void(const std::uint8_t*, std::size_t)>;
using RecordSource = std::function<void(const RecordSink&)>;

class Builder {
 public:
  Builder(const TileSet& tiles, const fs::path& out, const CopcOptions& options, Feedback& feedback)
      : tiles_(tiles), out_(out), options_(options), feedback_(feedback), file_(out) {
    record_length_ = kFormat6Length + (tiles.chainage ? sizeof(double) : 0);
    scale_ = tiles.scale;
    cube_ = OctreeCube::around(tiles.lo, tiles.hi, scale_.minCoeff());
    // Whole kilometres near the centre, as the tiles' offsets (docs/formats.md#las).
    for (int k = 0; k < 3; ++k) offset_[k] = std::round(cube_.center[k] / 1000.0) * 1000.0;
    laszip_ = laz::LaszipVlr::for_format(6, static_cast<std::uint16_t>(record_length_ - kFormat6Length));
    laszip_.chunk_size = laz::kVariableChunkSize;  // COPC: one chunk per node, of any size
    encoder_ = laz::make_chunk_encoder(laszip_);
  }

  CopcSummary run() {
    write_head();
    progress_total_ = 2 * tiles_.points;
    feedback_.progress_begin("COPC", progress_total_);
    const VoxelKey root{};
    if (tiles_.points <= options_.memory_points) {
      std::vector<std::uint8_t> records;
      records.reserve(static_cast<std::size_t>(tiles_.points) * record_length_);
      read_tiles([&](const std::uint8_t* r, std::size_t n) { records.insert(records.end(), r, r + n * record_length_); });
      build_in_memory(root, std::move(records));
    } else {
      spill_ = std::make_unique<RecordSpill>(scratch_path(), record_length_, out_.string());
      stream_pass(root, [&](const RecordSink& sink) { read_tiles(sink); }, [] {});
    }
    feedback_.progress_end();
    finish();
    summary_.tiles = tiles_.files.size();
    summary_.points = totals_.count;
    summary_.nodes = entries_.size();
    summary_.scratch_bytes = spill_ ? spill_->bytes_written() : 0;
    summary_.cube = cube_;
    return summary_;
  }

 private:
  fs::path scratch_path() const {
    return out_.parent_path() / fmt::format(".{}.scratch-{}", out_.filename().string(), ::getpid());
  }

  // Header placeholder and the VLRs: the info VLR first (COPC 1.0: at byte 375), the
  // WKT, the extra bytes, the LASzip VLR; then the chunk table's offset, filled in last.
  void write_head() {
    std::vector<std::uint8_t> head(las_hdr::kSize14, 0);
    LasRecord::make(kCopcUserId, kInfoRecordId, "COPC info", CopcInfo{}.serialize()).serialize(head);
    vlr_count_ = 1;
    if (!tiles_.wkt.empty()) {
      std::vector<std::uint8_t> wkt(tiles_.wkt.begin(), tiles_.wkt.end());
      wkt.push_back(0);
      LasRecord::make(kLasProjectionUserId, kLasWktRecordId, "OGC WKT coordinate system", std::move(wkt)).serialize(head);
      ++vlr_count_;
    }
    if (tiles_.chainage) {
      LasRecord::make(kLasSpecUserId, kLasExtraBytesRecordId, "Extra Bytes",
                      LasExtraBytesField::descriptor("chainage", las_extra::kDouble, "chainage of the trolley, m"))
          .serialize(head);
      ++vlr_count_;
    }
    LasRecord::make(laz::kLaszipUserId, laz::kLaszipRecordId, "LASzip variable chunks, TMLS", laszip_.serialize())
        .serialize(head);
    ++vlr_count_;
    offset_to_points_ = head.size();
    const std::int64_t placeholder = -1;
    head.resize(head.size() + sizeof placeholder);
    put<std::int64_t>(head.data() + offset_to_points_, placeholder);
    file_.write(head.data(), head.size());
    position_ = head.size();
  }

  // Every point of every tile, as format 6 records at the COPC's scale and offset.
  void read_tiles(const RecordSink& sink) {
    std::vector<LasPoint> points;
    std::vector<std::uint8_t> records;
    const Vec3 inv_scale = scale_.cwiseInverse();
    for (const fs::path& path : tiles_.files) {
      LasReader reader(path);
      const LasHeaderInfo& h = reader.header();
      const Vec3 tol = 0.5 * h.scale + Vec3::Constant(1e-9);
      std::uint64_t index = 0;
      while (reader.read(points, 65536) > 0) {
        records.resize(points.size() * record_length_);
        std::uint8_t* r = records.data();
        for (const LasPoint& p : points) {
          const Vec3 xyz(p.x, p.y, p.z);
          if (!((xyz - h.min).minCoeff() >= -tol.maxCoeff() && (h.max - xyz).minCoeff() >= -tol.maxCoeff())) {
            throw InputError(path.string(), 0, "",
                             fmt::format("point {} at ({}, {}, {}) lies outside the header's bounds ({}, {}, {}) to "
                                         "({}, {}, {})",
                                         index, p.x, p.y, p.z, h.min.x(), h.min.y(), h.min.z(), h.max.x(), h.max.y(),
                                         h.max.z()));
          }
          encode(p, inv_scale, path, index, r);
          r += record_length_;
          ++index;
        }
        progress_done_ += points.size();
        feedback_.progress_update(progress_done_);
        sink(records.data(), points.size());
      }
    }
  }

  // Point data record format 6 (R15 table 13, io/las_record.hpp) and the chainage
  // double after it; the coordinates quantised here, within the int32 range.
  void encode(const LasPoint& p, const Vec3& inv_scale, const fs::path& path, std::uint64_t index, std::uint8_t* r) {
    const double v[3] = {p.x, p.y, p.z};
    std::int32_t q[3];
    for (int k = 0; k < 3; ++k) {
      const double f = std::nearbyint((v[k] - offset_[k]) * inv_scale[k]);
      if (!(std::abs(f) <= kLasIntLimit)) {
        throw InputError(path.string(), 0, "",
                         fmt::format("point {} at ({}, {}, {}) is more than 214 km from the cloud's centre ({}, {}, {})",
                                     index, p.x, p.y, p.z, offset_.x(), offset_.y(), offset_.z()));
      }
      q[k] = static_cast<std::int32_t>(f);
      totals_.lo[k] = std::min(totals_.lo[k], q[k]);
      totals_.hi[k] = std::max(totals_.hi[k], q[k]);
    }
    const unsigned return_number = las_record::pack_format6(p, q[0], q[1], q[2], record_length_, r);
    ++totals_.count;
    ++totals_.by_return[return_number - 1];
    totals_.gps_min = std::min(totals_.gps_min, p.gps_time);
    totals_.gps_max = std::max(totals_.gps_max, p.gps_time);
  }

  std::array<double, 3> place(const std::uint8_t* r) const {
    return cube_.place(get<std::int32_t>(r + 0) * scale_.x() + offset_.x(), get<std::int32_t>(r + 4) * scale_.y() + offset_.y(),
                       get<std::int32_t>(r + 8) * scale_.z() + offset_.z());
  }

  // A node's subtree from its points in memory: all of them when few or at the deepest
  // level, else one per cell of its grid, the rest to its children in order.
  void build_in_memory(const VoxelKey& key, std::vector<std::uint8_t> records) {
    const std::size_t n = records.size() / record_length_;
    if (n == 0) return;
    if (n <= options_.max_node_points || key.level >= cube_.max_level) {
      emit(key, records.data(), n);
      return;
    }
    cells_.assign(kCellsPerNode / 64, 0);
    std::vector<std::uint8_t> kept;
    std::array<std::vector<std::uint8_t>, 8> children;
    const std::uint8_t* r = records.data();
    for (std::size_t i = 0; i < n; ++i, r += record_length_) {
      const auto cell = cell_at(place(r), key.level);
      const std::size_t c = cell_in_node(cell);
      std::uint64_t& word = cells_[c >> 6];
      const std::uint64_t bit = std::uint64_t{1} << (c & 63);
      std::vector<std::uint8_t>& to = (word & bit) ? children[child_of(cell)] : kept;
      word |= bit;
      to.insert(to.end(), r, r + record_length_);
    }
    records = {};
    emit(key, kept.data(), kept.size() / record_length_);
    kept = {};
    for (unsigned c = 0; c < 8; ++c) {
      if (!children[c].empty()) build_in_memory(key.child(c & 1, (c >> 1) & 1, (c >> 2) & 1), std::move(children[c]));
    }
  }

  // The nodes of levels top.level to bottom - 1 under `top` (upper nodes) decided in
  // one pass over `source`: a point goes to the first of its nodes whose cell is free;
  // those left over are spilled by their node at level `bottom`, each then built on its
  // own. `consumed` is called when the source has been read.
  void stream_pass(const VoxelKey& top, const RecordSource& source, const std::function<void()>& consumed) {
    ++summary_.passes;
    const int bottom = std::min(top.level + options_.pass_levels, cube_.max_level);
    struct Upper {
      std::vector<std::uint64_t> cells;
      RecordSpill::Run kept;
    };
    std::map<VoxelKey, Upper> upper;
    std::map<VoxelKey, RecordSpill::Run> below;
    // The last node looked up at each level: points come in runs of neighbours.
    std::vector<std::pair<VoxelKey, Upper*>> last(static_cast<std::size_t>(bottom - top.level), {VoxelKey{-1}, nullptr});
    std::pair<VoxelKey, RecordSpill::Run*> last_below{VoxelKey{-1}, nullptr};
    source([&](const std::uint8_t* records, std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint8_t* r = records + i * record_length_;
        const auto t = place(r);
        bool placed = false;
        for (int d = top.level; d < bottom && !placed; ++d) {
          const auto cell = cell_at(t, d);
          const VoxelKey key = node_of(cell, d);
          auto& [last_key, node] = last[static_cast<std::size_t>(d - top.level)];
          if (!node || last_key != key) {
            node = &upper[key];
            last_key = key;
            if (node->cells.empty()) node->cells.assign(kCellsPerNode / 64, 0);
          }
          const std::size_t c = cell_in_node(cell);
          std::uint64_t& word = node->cells[c >> 6];
          const std::uint64_t bit = std::uint64_t{1} << (c & 63);
          if (!(word & bit)) {
            word |= bit;
            spill_->append(node->kept, r);
            placed = true;
          }
        }
        if (!placed) {
          const VoxelKey key = node_of(cell_at(t, bottom), bottom);
          if (!last_below.second || last_below.first != key) last_below = {key, &below[key]};
          spill_->append(*last_below.second, r);
        }
      }
    });
    consumed();
    for (auto& [key, node] : upper) {
      node.cells = {};
      emit_run(key, node.kept);
    }
    upper.clear();
    for (auto& [key, run] : below) build_run(key, run);
  }

  // A node's subtree from its points in the scratch file.
  void build_run(const VoxelKey& key, RecordSpill::Run& run) {
    if (run.count == 0) return;
    if (key.level >= cube_.max_level) {
      emit_run(key, run);
    } else if (run.count <= options_.memory_points) {
      std::vector<std::uint8_t> records;
      records.reserve(static_cast<std::size_t>(run.count) * record_length_);
      spill_->read(run, [&](const std::uint8_t* r, std::size_t n) { records.insert(records.end(), r, r + n * record_length_); });
      spill_->release(run);
      build_in_memory(key, std::move(records));
    } else {
      stream_pass(key, [&](const RecordSink& sink) { spill_->read(run, sink); }, [&] { spill_->release(run); });
    }
  }

  void emit_run(const VoxelKey& key, RecordSpill::Run& run) {
    if (run.count == 0) return;
    const std::uint64_t n = run.count;
    spill_->read(run, [&](const std::uint8_t* r, std::size_t m) {
      encoder_->add_records(r, m);
    });
    spill_->release(run);
    finish_chunk(key, n);
  }

  void emit(const VoxelKey& key, const std::uint8_t* records, std::size_t n) {
    if (n == 0) return;
    encoder_->add_records(records, n);
    finish_chunk(key, n);
  }

  // The node's chunk, appended to the point data.
  void finish_chunk(const VoxelKey& key, std::uint64_t n) {
    if (n > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
      throw InputError(tiles_.files.front().string(), 0, "",
                       fmt::format("{} points at one place (node {}-{}-{}-{}): more than a COPC node holds", n, key.level,
                                   key.x, key.y, key.z));
    }
    chunk_.clear();
    encoder_->finish(chunk_);
    file_.write(chunk_.data(), chunk_.size());
    entries_.push_back({key, position_, static_cast<std::int32_t>(chunk_.size()), static_cast<std::int32_t>(n)});
    chunks_.push_back({n, chunk_.size()});
    position_ += chunk_.size();
    summary_.depth = std::max(summary_.depth, key.level);
    progress_done_ += n;
    feedback_.progress_update(progress_done_);
  }

  // The chunk table, the hierarchy EVLR (one page, the nodes in key order), then the
  // header and the info VLR with what is now known.
  void finish() {
    const std::uint64_t table_at = position_;
    const std::vector<std::uint8_t> table = laz::serialize_chunk_table(chunks_, /*with_point_counts=*/true);
    file_.write(table.data(), table.size());
    position_ += table.size();

    std::vector<HierarchyEntry> sorted = entries_;
    std::sort(sorted.begin(), sorted.end(), [](const HierarchyEntry& a, const HierarchyEntry& b) { return a.key < b.key; });
    const std::uint64_t evlr_at = position_;
    std::vector<std::uint8_t> evlr;
    LasRecord::make(kCopcUserId, kHierarchyRecordId, "EPT hierarchy", serialize_hierarchy_page(sorted), /*extended=*/true)
        .serialize(evlr);
    file_.write(evlr.data(), evlr.size());
    position_ += evlr.size();
    const std::uint64_t page_size = sorted.size() * kEntrySize;

    LasHeader h;
    h.global_encoding = kLasWkt | (tiles_.adjusted_standard_gps_time ? kLasAdjustedStandardGpsTime : 0);
    h.system_identifier = "TMLS";
    h.generating_software = "TMLS";
    h.creation_day = tiles_.creation_day;
    h.creation_year = tiles_.creation_year;
    h.offset_to_point_data = static_cast<std::uint32_t>(offset_to_points_);
    h.vlr_count = vlr_count_;
    h.point_format = 6;
    h.compressed = true;
    h.point_record_length = static_cast<std::uint16_t>(record_length_);
    h.point_count = totals_.count;
    h.points_by_return = totals_.by_return;
    h.scale = scale_;
    h.offset = offset_;
    for (int k = 0; k < 3; ++k) {
      h.min[k] = totals_.lo[k] * scale_[k] + offset_[k];
      h.max[k] = totals_.hi[k] * scale_[k] + offset_[k];
    }
    h.evlr_start = evlr_at;
    h.evlr_count = 1;
    const std::vector<std::uint8_t> header = h.serialize();
    file_.seek(0);
    file_.write(header.data(), header.size());

    CopcInfo info;
    info.center_x = cube_.center.x();
    info.center_y = cube_.center.y();
    info.center_z = cube_.center.z();
    info.halfsize = cube_.halfsize;
    info.spacing = cube_.spacing();
    info.root_hierarchy_offset = evlr_at + las_evlr::kHeaderSize;
    info.root_hierarchy_size = page_size;
    info.gps_time_min = totals_.gps_min;
    info.gps_time_max = totals_.gps_max;
    const std::vector<std::uint8_t> payload = info.serialize();
    file_.seek(las_hdr::kSize14 + las_vlr::kHeaderSize);
    file_.write(payload.data(), payload.size());
    const auto table_offset = static_cast<std::int64_t>(table_at);
    file_.seek(offset_to_points_);
    file_.write(&table_offset, sizeof table_offset);
    file_.seek(position_);
    file_.commit();
    summary_.bytes = position_;
  }

  const TileSet& tiles_;
  fs::path out_;
  CopcOptions options_;
  Feedback& feedback_;
  AtomicFile file_;
  std::size_t record_length_ = kFormat6Length;
  Vec3 scale_ = Vec3::Constant(0.0001);
  Vec3 offset_ = Vec3::Zero();
  OctreeCube cube_;
  laz::LaszipVlr laszip_;
  std::unique_ptr<laz::ChunkEncoder> encoder_;
  std::unique_ptr<RecordSpill> spill_;
  std::uint32_t vlr_count_ = 0;
  std::size_t offset_to_points_ = 0;
  std::uint64_t position_ = 0;
  CloudTotals totals_;
  std::vector<std::uint64_t> cells_;
  std::vector<std::uint8_t> chunk_;
  std::vector<HierarchyEntry> entries_;
  std::vector<laz::ChunkEntry> chunks_;
  std::uint64_t progress_total_ = 0, progress_done_ = 0;
  CopcSummary summary_;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

bool CopcOptions::is_valid(std::string* error) const {
  auto fail = [&](std::string why) {
    if (error) *error = std::move(why);
    return false;
  };
  if (max_node_points < 1) return fail("max_node_points must be at least 1");
  if (memory_points < max_node_points) return fail("memory_points must be at least max_node_points");
  if (pass_levels < 1 || pass_levels > 4) return fail("pass_levels must be 1 to 4");
  return true;
}

std::vector<fs::path> find_cloud_tiles(const fs::path& run_dir) {
  const fs::path cloud = run_dir / "cloud";
  std::error_code ec;
  if (!fs::is_directory(cloud, ec)) {
    throw InputError(run_dir.string(), 0, "", "no cloud/ folder: not an output folder of `tmls process`");
  }
  std::vector<fs::path> tiles;
  for (const fs::directory_entry& e : fs::directory_iterator(cloud, ec)) {
    const std::string ext = lower(e.path().extension().string());
    if ((ext == ".las" || ext == ".laz") && e.is_regular_file(ec)) tiles.push_back(e.path());
  }
  if (ec) throw InputError(cloud.string(), 0, "", fmt::format("cannot list the folder: {}", ec.message()));
  std::sort(tiles.begin(), tiles.end(), [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  for (std::size_t i = 1; i < tiles.size(); ++i) {
    if (lower(tiles[i].stem().string()) == lower(tiles[i - 1].stem().string())) {
      throw InputError(tiles[i].string(), 0, "",
                       fmt::format("the same tile as {}: an output folder holds its tiles as LAS or as LAZ, not both",
                                   tiles[i - 1].filename().string()));
    }
  }
  if (tiles.empty()) throw InputError(cloud.string(), 0, "", "no .las or .laz tile in the folder");
  return tiles;
}

CopcSummary write_copc(std::span<const fs::path> tiles, const fs::path& out, const CopcOptions& options,
                       Feedback& feedback) {
  if (std::string why; !options.is_valid(&why)) throw std::invalid_argument("write_copc: " + why);
  const TileSet set = inspect_tiles(tiles);
  Builder builder(set, out, options, feedback);
  return builder.run();
}

}  // namespace tmls::copc
