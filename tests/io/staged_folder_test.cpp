#include "tmls/io/staged_folder.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;
using test::read_text;
using test::write_text;

TEST(StagedFolder, NewFolderAppearsOnlyOnCommit) {
  ScratchDir dir;
  const fs::path out = dir / "out";
  {
    StagedFolder staged(out);
    EXPECT_EQ(staged.path().parent_path(), fs::absolute(dir.path()).lexically_normal());
    write_text(staged.path() / "a.txt", "new");
    EXPECT_FALSE(fs::exists(out));
    staged.commit();
  }
  EXPECT_EQ(read_text(out / "a.txt"), "new");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);  // no staging left
}

TEST(StagedFolder, CommitReplacesTheWholePreviousOutput) {
  ScratchDir dir;
  const fs::path out = dir / "out";
  fs::create_directories(out / "cloud");
  write_text(out / "report.json", "{}");
  write_text(out / "cloud/K0+050.las", "old tile");
  {
    StagedFolder staged(out);
    write_text(staged.path() / "report.json", "{\"new\": 1}");
    staged.commit();
  }
  EXPECT_EQ(read_text(out / "report.json"), "{\"new\": 1}");
  EXPECT_FALSE(fs::exists(out / "cloud"));  // nothing of the old run is kept
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(StagedFolder, NoCommitLeavesThePreviousOutputUntouched) {
  ScratchDir dir;
  const fs::path out = dir / "out";
  fs::create_directories(out);
  write_text(out / "report.json", "old");
  {
    StagedFolder staged(out);
    write_text(staged.path() / "report.json", "half");
  }  // an exception would end here
  EXPECT_EQ(read_text(out / "report.json"), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(StagedFolder, StagingOfAKilledRunIsRemovedByTheNextRun) {
  ScratchDir dir;
  const fs::path out = dir / "out";
  // A child that exits at once: its pid is then free, as after kill -9.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);
  const fs::path stale = dir / (".out.staging-" + std::to_string(child));
  fs::create_directories(stale);
  write_text(stale / "trajectory.csv", "partial");
  const fs::path other = dir / ".outer.staging-1";  // another folder's: left alone
  fs::create_directories(other);
  StagedFolder staged(out);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(other));
}

TEST(StagedFolder, AnErrorInsideTheStagingFolderNamesTheDestination) {
  ScratchDir dir;
  const fs::path out = dir / "out";
  StagedFolder staged(out);
  const OutputError inside((staged.path() / "cloud" / "K0+000.las").string(), "No space left on device");
  const OutputError shown = staged.shown_as_final(inside);
  EXPECT_EQ(shown.path(), (staged.final_path() / "cloud" / "K0+000.las").string());
  EXPECT_THAT(shown.reason(), ::testing::StartsWith("No space left on device; "));
  EXPECT_THAT(shown.reason(), ::testing::EndsWith(staged.final_path().string() + " is left as it was"));
  const OutputError elsewhere("/somewhere/else.csv", "Permission denied");
  EXPECT_EQ(staged.shown_as_final(elsewhere).path(), "/somewhere/else.csv");
  EXPECT_EQ(staged.shown_as_final(elsewhere).reason(), "Permission denied");
}

TEST(StagedFolder, RefusesWhatItMustNotReplace) {
  ScratchDir dir;
  write_text(dir / "file", "x");
  try {
    StagedFolder staged(dir / "file");
    FAIL() << "no error";
  } catch (const OutputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("a file is in the way"));
  }
  fs::create_directories(dir / "mine");
  write_text(dir / "mine/notes.txt", "keep");
  EXPECT_INPUT_ERROR(StagedFolder(dir / "mine"), "mine", "holds no earlier output");
  EXPECT_EQ(read_text(dir / "mine/notes.txt"), "keep");
  fs::create_directories(dir / "empty");
  EXPECT_NO_THROW(StagedFolder(dir / "empty"));
  EXPECT_THROW(StagedFolder("/dev/null/out"), OutputError);
}

TEST(StagedFolder, OutputMayNotHoldOrBeInsideInputs) {
  ScratchDir dir;
  const fs::path survey = dir / "survey";
  fs::create_directories(survey);
  const std::vector<fs::path> inputs = {survey / "survey.toml", dir / "elsewhere/imu.csv"};
  EXPECT_INPUT_ERROR(check_output_folder_against_inputs(survey, survey, inputs), "is the survey folder");
  EXPECT_INPUT_ERROR(check_output_folder_against_inputs(survey / "out/", survey, inputs), "inside the survey folder");
  EXPECT_INPUT_ERROR(check_output_folder_against_inputs(dir.path(), survey, inputs), "holds the input");
  EXPECT_INPUT_ERROR(check_output_folder_against_inputs(dir / "elsewhere", survey, inputs), "imu.csv");
  EXPECT_NO_THROW(check_output_folder_against_inputs(dir / "out", survey, inputs));
  EXPECT_NO_THROW(check_output_folder_against_inputs(dir / "survey2", survey, inputs));  // a prefix, not inside
}

}  // namespace
}  // namespace tmls
