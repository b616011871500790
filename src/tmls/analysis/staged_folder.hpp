#pragma once
// A folder built under a temporary name beside its destination and swapped into place
// on commit() (the old folder moved aside, then removed), so a reader never sees a
// half-written OUT/sections or compare folder. Not committed = removed.
#include <filesystem>

namespace tmls::analysis {

class StagedFolder {
 public:
  explicit StagedFolder(std::filesystem::path final_dir);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  const std::filesystem::path& path() const { return stage_; }
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path stage_;
  bool committed_ = false;
};

}  // namespace tmls::analysis
