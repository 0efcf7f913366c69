// The host's logger: one line per message on stderr, "[level] message".
#pragma once

#include <nbv/services.h>

#include <mutex>

namespace nbv {

class ConsoleLogger final : public Logger {
 public:
  explicit ConsoleLogger(LogLevel min_level = LogLevel::kInfo) : min_(min_level) {}
  void log(LogLevel level, std::string_view message) override;

 private:
  LogLevel min_;
  std::mutex mutex_;
};

}  // namespace nbv
