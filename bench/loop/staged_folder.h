// An output folder that is replaced whole or not at all: files go to a sibling staging folder,
// which takes the folder's place only when everything is written. A reader (or a crash) sees the
// old folder or the new one, never a mix.
#pragma once

#include <filesystem>
#include <string>

namespace nbv {

class StagedFolder {
 public:
  // Refuses (ConfigError) a non-empty `dir` unless `force`, and with `force` a folder that does
  // not hold `marker` (a previous output of the same kind), so --force never wipes a stranger's
  // files. Creates the staging folder.
  StagedFolder(const std::string& dir, bool force, const std::string& marker);
  ~StagedFolder();  // removes the staging folder unless committed
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  // Moves the staging folder into place (the old content, if any, is removed after the swap).
  void commit();

 private:
  std::filesystem::path dir_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace nbv
