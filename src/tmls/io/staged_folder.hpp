#pragma once
// An output folder that always holds exactly one run's complete output, the old one
// or the new one (docs/formats.md#output-folder). The run writes into a staging
// folder beside the destination, `.<name>.staging-<pid>`; commit() swaps the two in
// one atomic rename (renameat2 RENAME_EXCHANGE) and removes the old output. A run
// that fails or is killed never touches the destination; its staging folder is
// removed by the destructor or, after kill -9, by the next run into that folder.
//
//   StagedFolder out(final_dir);          // refuses a destination it must not replace
//   write_everything_into(out.path());
//   out.commit();                         // destination = the new output
#include <filesystem>
#include <vector>

#include "tmls/core/error.hpp"

namespace tmls {

class StagedFolder {
 public:
  // `final_dir` may not exist yet. It is refused (InputError) when it is a file, or a
  // non-empty folder that holds no earlier output (no `marker` file in it, e.g.
  // report.json): replacing it would delete what the user keeps there. Folders it
  // cannot create throw OutputError.
  explicit StagedFolder(const std::filesystem::path& final_dir,
                        const std::filesystem::path& marker = "report.json");
  ~StagedFolder();  // not committed: the staging folder is removed
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::filesystem::path& path() const { return staging_; }      // write here
  const std::filesystem::path& final_path() const { return final_; }  // absolute
  // Syncs the staging folder, swaps it in, removes the previous output.
  void commit();
  // `error` with a path inside the staging folder given as the same path in the
  // destination, and the reason saying that the destination is unchanged.
  OutputError shown_as_final(const OutputError& error) const;

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

// Refuses (InputError) an output folder that would overwrite or delete an input:
// equal to or inside `survey_folder`, or holding any of `inputs` (a swap of the
// folder would remove them).
void check_output_folder_against_inputs(const std::filesystem::path& out_dir,
                                        const std::filesystem::path& survey_folder,
                                        const std::vector<std::filesystem::path>& inputs);

}  // namespace tmls
