#include "tmls/io/trajectory_csv.hpp"

#include <fmt/format.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <iterator>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/io/fixed_text.hpp"

namespace tmls {
namespace {

// Degrees with 7 decimals (2e-9 rad); a heading that rounds to 360 is written as 0.
double heading_deg_for_file(double heading_rad) {
  const double deg = rad_to_deg(wrap_two_pi(heading_rad));
  return deg >= 359.99999995 ? deg - 360.0 : deg;
}

// Blocks formatted ahead of the writer: enough to keep both cores busy, few enough
// (a megabyte each) to stay small beside the trajectory itself.
constexpr std::size_t kMaxBlocksInFlight = 4;

}  // namespace

void write_trajectory_csv(const std::filesystem::path& path, const Trajectory& trajectory, std::size_t decimation) {
  TrajectoryView view(trajectory, decimation);
  write_trajectory_csv(path, view);
}

void write_trajectory_csv(const std::filesystem::path& path, TrajectorySource& source) {
  const TrajectoryLayout layout = source.layout();
  const bool chainage = layout.chainage;
  const bool sigma = layout.sigma;

  AtomicFile file(path);
  std::string header = fmt::format("time_s,{}east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg{}\n",
                                   chainage ? "chainage_m," : "", sigma ? ",sigma_east_m,sigma_north_m,sigma_height_m" : "");
  file.write(header.data(), header.size());
  // Columns in fixed point (docs/formats.md#trajectory): the fast formatter gives the
  // same characters as "{:.Nf}" at a fraction of the cost (io/fixed_text.hpp).
  // At most 11 numbers and their separators a row.
  constexpr std::size_t kMaxRowChars = 11 * (kMaxFixedChars + 1);
  auto format_row = [&](char* out, const TrajectoryEpoch& e) {
    const Vec3& p = e.position_nav;
    const Attitude& a = e.attitude;
    out = put_fixed<6>(out, e.time_s);
    *out++ = ',';
    if (chainage) {
      out = put_fixed<4>(out, e.chainage_m);
      *out++ = ',';
    }
    for (int k = 0; k < 3; ++k) {
      out = put_fixed<4>(out, p[k]);
      *out++ = ',';
    }
    out = put_fixed<7>(out, heading_deg_for_file(a.heading));
    *out++ = ',';
    out = put_fixed<7>(out, rad_to_deg(a.pitch));
    *out++ = ',';
    out = put_fixed<7>(out, rad_to_deg(a.roll));
    if (sigma) {
      const Vec3& sg = e.sigma_nav;
      for (int k = 0; k < 3; ++k) {
        *out++ = ',';
        out = put_fixed<5>(out, sg[k]);
      }
    }
    *out++ = '\n';
    return out;
  };
  // Blocks of rows are read in order, formatted side by side and written in their
  // order, so the formatting of one block overlaps the write of the one before; the
  // bytes are those of a row-by-row loop.
  constexpr std::size_t kRowsPerBlock = 8192;
  // A block's epochs and text buffer, reused: a fresh 1.2 MB string per block would be
  // zeroed and faulted in each time.
  struct Block {
    std::vector<TrajectoryEpoch> epochs;
    std::size_t rows = 0;
    std::string text;
    std::size_t used = 0;
  };
  std::vector<std::unique_ptr<Block>> blocks;
  std::vector<Block*> free_blocks;
  std::mutex blocks_mutex;
  tbb::parallel_pipeline(
      kMaxBlocksInFlight,
      tbb::make_filter<void, Block*>(tbb::filter_mode::serial_in_order,
                                     [&](tbb::flow_control& fc) -> Block* {
                                       Block* t = nullptr;
                                       {
                                         std::lock_guard lock(blocks_mutex);
                                         if (free_blocks.empty()) {
                                           blocks.push_back(std::make_unique<Block>());
                                           blocks.back()->epochs.resize(kRowsPerBlock);
                                           blocks.back()->text.resize(kRowsPerBlock * 144 + kMaxRowChars);
                                           free_blocks.push_back(blocks.back().get());
                                         }
                                         t = free_blocks.back();
                                         free_blocks.pop_back();
                                       }
                                       t->rows = source.read(t->epochs.data(), kRowsPerBlock);
                                       if (t->rows == 0) {
                                         std::lock_guard lock(blocks_mutex);
                                         free_blocks.push_back(t);
                                         fc.stop();
                                         return nullptr;
                                       }
                                       return t;
                                     }) &
          tbb::make_filter<Block*, Block*>(tbb::filter_mode::parallel,
                                           [&](Block* t) {
                                             // Rows written in place; room for a longest
                                             // row is kept ahead of each.
                                             std::string& text = t->text;
                                             std::size_t used = 0;
                                             for (std::size_t r = 0; r < t->rows; ++r) {
                                               if (text.size() - used < kMaxRowChars) text.resize(2 * text.size());
                                               used = static_cast<std::size_t>(format_row(text.data() + used, t->epochs[r]) -
                                                                               text.data());
                                             }
                                             t->used = used;
                                             return t;
                                           }) &
          tbb::make_filter<Block*, void>(tbb::filter_mode::serial_in_order, [&](Block* t) {
            file.write(t->text.data(), t->used);
            std::lock_guard lock(blocks_mutex);
            free_blocks.push_back(t);
          }));
  file.commit();
}

Trajectory read_trajectory_csv(const std::filesystem::path& path) {
  enum Col : std::size_t { Time, East, North, Height, Heading, Pitch, Roll, Chainage, SigmaE, SigmaN, SigmaH };
  CsvReader csv(path, {"time_s", "east_m", "north_m", "height_m", "heading_deg", "pitch_deg", "roll_deg"},
                {"chainage_m", "sigma_east_m", "sigma_north_m", "sigma_height_m"});
  const bool chainage = csv.has_column(Chainage);
  const bool sigma = csv.has_column(SigmaE) && csv.has_column(SigmaN) && csv.has_column(SigmaH);
  Trajectory t;
  RisingTimeCheck rising;
  while (csv.next()) {
    t.time_s.push_back(rising.check(csv, Time));
    if (chainage) t.chainage_m.push_back(csv.number(Chainage));
    t.position_nav.emplace_back(csv.number(East), csv.number(North), csv.number(Height));
    t.attitude.push_back(
        Attitude{wrap_two_pi(deg_to_rad(csv.number(Heading))), deg_to_rad(csv.number(Pitch)), deg_to_rad(csv.number(Roll))});
    if (sigma) t.sigma_nav.emplace_back(csv.number(SigmaE), csv.number(SigmaN), csv.number(SigmaH));
  }
  if (t.empty()) throw InputError(path.string(), 0, "", "no data rows after the header");
  return t;
}

}  // namespace tmls
