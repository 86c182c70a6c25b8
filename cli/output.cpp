#include "cli/output.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "core/base/json_field.h"

namespace lumiere {

void AddOutputFlags(CLI::App* command, OutputFlags* flags, const std::string& json_help) {
  command->add_flag("--json", flags->json, json_help);
  command->add_flag("--quiet", flags->quiet,
                    "Nothing on stdout or stderr but errors (with --json, only the JSON); no progress");
}

void PrintJson(const nlohmann::json& document) { std::cout << ToJsonText(document, 2) << "\n"; }

void PrintWarning(const OutputFlags& flags, const std::string& line, const char* prefix) {
  if (flags.quiet) return;
  if (*prefix) std::cerr << prefix << ": ";
  std::cerr << line << "\n";
}

void PrintWarnings(const OutputFlags& flags, const Warnings& warnings) {
  for (const Warning& w : warnings) PrintWarning(flags, w.ToString());
}

ProgressLine::ProgressLine(bool quiet, std::function<bool()> interrupted)
    : show_(!quiet && ::isatty(2)), interrupted_(std::move(interrupted)) {}

Progress ProgressLine::Stage(const std::string& stage) {
  return [this, stage](double f) {
    const int percent = int(100 * f);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stage == stage_ && percent <= percent_) return !interrupted_();
      stage_ = stage;
      percent_ = percent;
    }
    char text[96];
    std::snprintf(text, sizeof text, "%-12s %3d%%", stage.c_str(), percent);
    Show(text);
    return !interrupted_();
  };
}

bool ProgressLine::Count(const std::string& stage, size_t done, size_t total) {
  char text[96];
  if (total > 0)
    std::snprintf(text, sizeof text, "%-12s %zu/%zu", stage.c_str(), done, total);
  else
    std::snprintf(text, sizeof text, "%-12s %zu", stage.c_str(), done);
  Show(text);
  return !interrupted_();
}

void ProgressLine::Show(const std::string& text) {
  if (!show_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  std::fprintf(stderr, "\r%-*s", int(std::max(width_, text.size())), text.c_str());
  std::fflush(stderr);
  width_ = std::max(width_, text.size());
}

void ProgressLine::Done() {
  std::lock_guard<std::mutex> lock(mutex_);
  stage_.clear();
  percent_ = -1;
  if (!show_ || width_ == 0) return;
  std::fprintf(stderr, "\r%-*s\r", int(width_), "");
  std::fflush(stderr);
  width_ = 0;
}

void TerminalProgress::Note(const std::string& line) {
  if (!quiet_) std::cerr << line << "\n";
}

void TerminalProgress::Warn(const Warning& warning) {
  if (!quiet_) std::cerr << "warning: " << warning.ToString() << "\n";
}

}  // namespace lumiere
