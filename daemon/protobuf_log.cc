#include "daemon/protobuf_log.h"

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

#include <google/protobuf/stubs/logging.h>

#include "pipeline/core/json_string.h"

namespace articula::daemon {

namespace {

constexpr int kFirst = 3;                       // logged as they come
constexpr std::chrono::seconds kEvery{60};      // then a count at most this often

struct Folded {
  std::mutex mutex;
  int seen = 0;
  int held = 0;  // since the last line
  std::string last;
  std::chrono::steady_clock::time_point next{};
};

Folded& State() {
  static Folded f;
  return f;
}

void Handle(google::protobuf::LogLevel level, const char* file, int line, const std::string& message) {
  (void)file;
  (void)line;
  Folded& f = State();
  std::lock_guard<std::mutex> lock(f.mutex);
  const auto now = std::chrono::steady_clock::now();
  const bool fatal = level == google::protobuf::LOGLEVEL_FATAL;
  if (fatal || f.seen < kFirst) {
    ++f.seen;
    std::fprintf(stderr, "articulad: protobuf: %s%s\n", JsonString(message).c_str(),
                 !fatal && f.seen == kFirst ? " (more such complaints are counted, one line a minute)" : "");
    f.next = now + kEvery;
    return;
  }
  ++f.held;
  f.last = message;
  if (now >= f.next) {
    std::fprintf(stderr, "articulad: protobuf: %d more complaints (the last: %s)\n", f.held, JsonString(f.last).c_str());
    f.held = 0;
    f.next = now + kEvery;
  }
}

}  // namespace

void FoldProtobufLog() { google::protobuf::SetLogHandler(&Handle); }

}  // namespace articula::daemon
