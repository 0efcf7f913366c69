#include "loop/staged_folder.h"

#include <unistd.h>

#include <stdexcept>

#include "loop/run_config.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;

fs::path sibling(const fs::path& dir, const char* tag) {
  std::string name = ".";
  name.append(dir.filename().string()).append(".").append(tag).append(".");
  name.append(std::to_string(::getpid()));
  return dir.parent_path() / name;
}

}  // namespace

StagedFolder::StagedFolder(const std::string& dir, bool force, const std::string& marker) {
  if (dir.empty()) throw ConfigError("no output folder given (--out DIR)");
  dir_ = fs::absolute(fs::path(dir)).lexically_normal();
  if (dir_.filename().empty()) dir_ = dir_.parent_path();  // "out/" names "out"
  std::error_code ec;
  if (fs::exists(dir_) && !fs::is_directory(dir_))
    throw ConfigError(dir + ": exists and is not a folder; choose another --out");
  if (fs::is_directory(dir_) && !fs::is_empty(dir_)) {
    if (!force)
      throw ConfigError(dir +
                        ": folder is not empty; choose another --out or pass --force to "
                        "replace it");
    if (!fs::exists(dir_ / marker))
      throw ConfigError(dir + ": --force replaces only a previous output (a folder holding " +
                        marker + "); this folder holds other files");
  }
  fs::create_directories(dir_.parent_path(), ec);
  if (ec) throw ConfigError(dir + ": cannot create parent folder: " + ec.message());
  staging_ = sibling(dir_, "staging");
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw std::runtime_error(staging_.string() + ": cannot create folder: " + ec.message());
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedFolder::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(dir_)) {
    old = sibling(dir_, "old");
    fs::remove_all(old, ec);
    fs::rename(dir_, old, ec);
    if (ec) throw std::runtime_error("cannot move " + dir_.string() + " aside: " + ec.message());
  }
  fs::rename(staging_, dir_, ec);
  if (ec) {
    std::error_code back;
    if (!old.empty()) fs::rename(old, dir_, back);
    throw std::runtime_error("cannot move " + staging_.string() + " to " + dir_.string() + ": " +
                             ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace nbv
