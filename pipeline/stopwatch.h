// The run's clock: when the process started (a budget counts its start
// too) and each stage's seconds and rays.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/raycaster.h"
#include "report/report.h"

namespace lumiere {

// When this process started (the budget counts its start, loading some 280
// shared libraries, too): now less its age from /proc/self/stat (clock
// ticks since boot) and /proc/uptime; now where those cannot be read.
std::chrono::steady_clock::time_point ProcessStart();

// The run's stages: each one's time and the rays it traced.
class Stopwatch {
 public:
  void Lap(std::string key, std::string name) {
    const auto now = std::chrono::steady_clock::now();
    const uint64_t rays = RayCaster::RaysTraced();
    stages_.push_back(
        {std::move(key), std::move(name), std::chrono::duration<double>(now - last_).count(), rays - rays_});
    last_ = now;
    rays_ = rays;
  }
  const std::vector<ReportStage>& stages() const { return stages_; }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  uint64_t rays_ = RayCaster::RaysTraced();
  std::vector<ReportStage> stages_;
};

}  // namespace lumiere
