#include "core/base/notice.h"

#include <atomic>

namespace lumiere {
namespace {

std::atomic<void (*)(const std::string&)> g_sink{nullptr};

}  // namespace

void SetNoticeSink(void (*sink)(const std::string& line)) { g_sink = sink; }

void Notice(const std::string& line) {
  void (*sink)(const std::string&) = g_sink;
  if (sink) sink(line);
}

}  // namespace lumiere
