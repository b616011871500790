#include "tmls/analysis/staged_folder.hpp"

#include <fmt/format.h>
#include <unistd.h>

namespace tmls::analysis {

namespace fs = std::filesystem;

StagedFolder::StagedFolder(fs::path final_dir) : final_(std::move(final_dir)) {
  const fs::path parent = final_.parent_path().empty() ? fs::path(".") : final_.parent_path();
  stage_ = parent / fmt::format(".{}.tmp-{}", final_.filename().string(), ::getpid());
  fs::remove_all(stage_);
  fs::create_directories(stage_);
}

StagedFolder::~StagedFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(stage_, ec);
  }
}

void StagedFolder::commit() {
  const fs::path old = final_.parent_path() / fmt::format(".{}.old-{}", final_.filename().string(), ::getpid());
  if (fs::exists(final_)) fs::rename(final_, old);
  fs::rename(stage_, final_);
  committed_ = true;
  std::error_code ec;
  fs::remove_all(old, ec);
}

}  // namespace tmls::analysis
