// What every command shares on the terminal (docs/cli.md): --json and
// --quiet, warnings on stderr, and a progress line for long work.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "core/base/error.h"
#include "core/render/radiosity.h"
#include "pipeline/progress.h"

namespace lumiere {

// --json: the command's result as one JSON document on stdout (instead of
// the text for people). --quiet: nothing on stdout or stderr but errors
// (with --json, only the JSON).
struct OutputFlags {
  bool json = false;
  bool quiet = false;

  // Whether the text for people goes on stdout.
  bool Text() const { return !json && !quiet; }
};

// Adds --json (its help says what the document is) and --quiet.
void AddOutputFlags(CLI::App* command, OutputFlags* flags, const std::string& json_help);

// The document on stdout, indented by 2.
void PrintJson(const nlohmann::json& document);

// "warning: LINE" (or "PREFIX: LINE", or LINE when PREFIX is "") on stderr,
// unless --quiet.
void PrintWarning(const OutputFlags& flags, const std::string& line, const char* prefix = "warning");
void PrintWarnings(const OutputFlags& flags, const Warnings& warnings);

// One progress line on stderr ("\rSTAGE  42%" or "\rSTAGE  3/10"), shown
// only when stderr is a terminal and the command is not --quiet; each report
// also asks whether to go on (false once Ctrl-C or SIGTERM arrived).
class ProgressLine {
 public:
  ProgressLine(bool quiet, std::function<bool()> interrupted);
  ~ProgressLine() { Done(); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // A Progress callback (fraction 0..1) for `stage`; the line must outlive it.
  Progress Stage(const std::string& stage);
  // "STAGE  done/total" (total 0: "STAGE  done"); false when interrupted.
  bool Count(const std::string& stage, size_t done, size_t total);
  // Clears the line.
  void Done();

 private:
  void Show(const std::string& text);

  bool show_;
  std::function<bool()> interrupted_;
  // Stage callbacks are called from worker threads (the form-factor rows, the
  // pixel rows): the line is drawn under a lock, and a stage's percentage
  // never goes back (calls can arrive out of order).
  std::mutex mutex_;
  size_t width_ = 0;  // of the line now shown, 0 when none
  std::string stage_;
  int percent_ = -1;  // the last shown for stage_
};

// The pipeline's ProgressSink on a terminal: the progress line, notes and
// warnings on stderr, nothing when `quiet`.
class TerminalProgress : public ProgressSink {
 public:
  TerminalProgress(bool quiet, std::function<bool()> interrupted)
      : quiet_(quiet), line_(quiet, std::move(interrupted)) {}
  Progress Stage(const std::string& stage) override { return line_.Stage(stage); }
  bool Count(const std::string& stage, size_t done, size_t total) override {
    return line_.Count(stage, done, total);
  }
  void Done() override { line_.Done(); }
  void Note(const std::string& line) override;
  void Warn(const Warning& warning) override;

 private:
  bool quiet_;
  ProgressLine line_;
};

}  // namespace lumiere
