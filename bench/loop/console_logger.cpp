#include "loop/console_logger.h"

#include <cstdio>

namespace nbv {

void ConsoleLogger::log(LogLevel level, std::string_view message) {
  if (level < min_) return;
  static const char* names[] = {"debug", "info", "warning", "error"};
  std::lock_guard<std::mutex> lock(mutex_);
  std::fprintf(stderr, "[%s] %.*s\n", names[int(level)], int(message.size()), message.data());
}

}  // namespace nbv
