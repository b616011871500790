// The trajectory's spill file: what goes in comes back bit for bit, in order, as often
// as it is read; a file that is cut short or cannot be written is an OutputError.
#include "tmls/io/trajectory_spill.hpp"

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/trajectory_csv.hpp"
#include "tmls/io/trajectory_sbet.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

// A curve in UTM 50N with every field set, -0.0 among the positions.
Trajectory curve(std::size_t n, bool sigma) {
  Trajectory t;
  for (std::size_t k = 0; k < n; ++k) {
    const double x = static_cast<double>(k);
    t.time_s.push_back(345600.0 + 0.005 * x);
    t.chainage_m.push_back(1000.0 + 0.0061 * x);
    t.position_nav.emplace_back(525000.0 + 300.0 * std::sin(x * 1e-4), 4428000.0 + 0.006 * x, k == 0 ? -0.0 : 45.0 + 1e-5 * x);
    t.attitude.push_back(Attitude{wrap_two_pi(6.28 + 1e-4 * x), 0.002 + 1e-7 * x, wrap_pi(3.14159 + 1e-5 * x)});
    if (sigma) t.sigma_nav.emplace_back(0.001 + 1e-8 * x, 0.002, 0.003);
  }
  return t;
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void spill_all(const Trajectory& t, TrajectorySpill& spill) {
  TrajectoryView view(t);
  spill.start(view.layout(), view.size());
  TrajectoryEpoch e;
  while (view.next(e)) spill.push(e);
  spill.finish();
}

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), 3 * sizeof(double)) == 0; }

TEST(TrajectorySpill, RoundTripsEveryBitInOrderAsOftenAsRead) {
  for (bool sigma : {false, true}) {
    const Trajectory t = curve(10000, sigma);  // more than two blocks
    TrajectorySpill spill;
    spill_all(t, spill);
    EXPECT_EQ(spill.size(), t.size());
    EXPECT_EQ(spill.ends().first.time_s, t.time_s.front());
    EXPECT_EQ(spill.ends().last.chainage_m, t.chainage_m.back());
    for (int pass = 0; pass < 2; ++pass) {
      const Trajectory back = collect(*spill.open());
      EXPECT_EQ(back.time_s, t.time_s);
      EXPECT_EQ(back.chainage_m, t.chainage_m);
      EXPECT_EQ(back.sigma_nav, t.sigma_nav);
      ASSERT_EQ(back.size(), t.size());
      for (std::size_t k = 0; k < t.size(); ++k) {
        ASSERT_TRUE(same_bits(back.position_nav[k], t.position_nav[k])) << k;
        ASSERT_EQ(back.attitude[k].heading, t.attitude[k].heading);
        ASSERT_EQ(back.attitude[k].pitch, t.attitude[k].pitch);
        ASSERT_EQ(back.attitude[k].roll, t.attitude[k].roll);
      }
      EXPECT_TRUE(std::signbit(back.position_nav[0].z()));  // -0.0 stays -0.0 without an offset
    }
  }
}

TEST(TrajectorySpill, OffsetIsAddedToEveryPosition) {
  const Trajectory t = curve(100, false);
  TrajectorySpill spill;
  spill_all(t, spill);
  const Vec3 offset(0.25, -1.5, 0.0);
  const Trajectory back = collect(*spill.open(offset));
  for (std::size_t k = 0; k < t.size(); ++k) {
    Vec3 p = t.position_nav[k];
    p += offset;
    ASSERT_TRUE(same_bits(back.position_nav[k], p));
  }
  EXPECT_FALSE(std::signbit(back.position_nav[0].z()));  // -0.0 + 0.0
}

TEST(TrajectorySpill, LeavesNoFileInItsFolderWhileItLivesOrAfter) {
  ScratchDir dir;
  const Trajectory t = curve(10, true);
  {
    TrajectorySpill spill(dir.path());
    EXPECT_EQ(spill.path().parent_path(), dir.path());
    spill_all(t, spill);
    EXPECT_TRUE(fs::is_empty(dir.path()));  // unlinked at once: a killed run leaves nothing
    EXPECT_EQ(fs::file_size(spill.open_path()), 32u + 88u * t.size());
    EXPECT_EQ(collect(*spill.open()).time_s, t.time_s);
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(TrajectorySpill, WritersGiveTheBytesOfTheWholeTrajectory) {
  ScratchDir dir;
  const Trajectory t = curve(20000, true);
  TrajectorySpill spill;
  spill_all(t, spill);
  write_trajectory_csv(dir / "whole.csv", t);
  write_trajectory_csv(dir / "spilled.csv", *spill.open());
  EXPECT_EQ(file_bytes(dir / "whole.csv"), file_bytes(dir / "spilled.csv"));
  const Crs crs = Crs::resolve("EPSG:32650", "survey.toml");
  write_trajectory_sbet(dir / "whole.sbet", t, crs);
  write_trajectory_sbet(dir / "spilled.sbet", *spill.open(), crs);
  const std::string whole = file_bytes(dir / "whole.sbet");
  EXPECT_EQ(whole.size(), t.size() * kSbetRecordBytes);
  EXPECT_EQ(whole, file_bytes(dir / "spilled.sbet"));
}

TEST(TrajectorySpill, ACutShortFileIsAnOutputError) {
  const Trajectory t = curve(9000, false);
  TrajectorySpill spill;
  spill_all(t, spill);
  fs::resize_file(spill.open_path(), fs::file_size(spill.open_path()) - 88 * 10);
  auto reader = spill.open();
  std::vector<TrajectoryEpoch> epochs(t.size());
  try {
    reader->read(epochs.data(), epochs.size());
    FAIL() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("8990 of its 9000"), std::string::npos) << e.what();
  }
  ScratchDir dir;
  EXPECT_THROW(write_trajectory_csv(dir / "t.csv", *spill.open()), OutputError);
  EXPECT_FALSE(fs::exists(dir / "t.csv"));  // no file under the final name
}

TEST(TrajectorySpill, AFileThatCannotBeMadeOrFinishedIsAnOutputError) {
  ScratchDir dir;
  EXPECT_THROW(TrajectorySpill(dir / "no-such-folder"), OutputError);
  // A spill whose header was overwritten is not read as another trajectory.
  TrajectorySpill spill;
  spill_all(curve(10, false), spill);
  {
    std::fstream f(spill.open_path(), std::ios::in | std::ios::out | std::ios::binary);
    f.write("XXXXXXXX", 8);
  }
  EXPECT_THROW(spill.open(), OutputError);
}

TEST(TrajectorySpill, AWriteThatFailsIsAnOutputError) {
  // A file size limit of 1 MB (its signal ignored): the write past it fails with EFBIG,
  // as on a full disk.
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 1 << 20;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  bool thrown = false;
  try {
    TrajectorySpill spill;
    spill_all(curve(20000, false), spill);  // 1.7 MB
  } catch (const OutputError& e) {
    thrown = true;
    EXPECT_NE(std::string(e.what()).find("spill file"), std::string::npos) << e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(thrown);
}

}  // namespace
}  // namespace tmls
