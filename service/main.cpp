// lumiere-serve: `lumiere serve --source SPEC --data DIR [--scene DIR]
// [--listen HOST:PORT] [--token-file F] [--host NAME] [--tls-cert F --tls-key F]
// [--keep-free SIZE]` (app/serve_command.cpp runs it). An executable of its
// own, as lumiere-bench is, so that the command line carries none of the
// service's libraries (HTTP, TLS, zip, JPEG). Started with kWorkerArgument it
// is the service's recovery worker (service/worker.h).
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/exit_codes.h"
#include "cli/flags.h"
#include "cli/signals.h"
#include "core/base/error.h"
#include "core/base/interrupt.h"
#include "service/server.h"
#include "service/worker.h"

namespace lumiere {
namespace {

// "500M", "2G", "1048576" -> bytes.
uint64_t ParseSize(const std::string& text) {
  size_t used = 0;
  double value = -1;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
  }
  const std::string unit = text.substr(used);
  const double scale = unit.empty() || unit == "B" ? 1
                       : unit == "K"               ? 1024.0
                       : unit == "M"               ? 1048576.0
                       : unit == "G"               ? 1073741824.0
                                                   : -1;
  if (!(value >= 0) || scale < 0 || value * scale > 1e18)
    throw InputError("--keep-free", "", "expected a size such as 500M or 2G, got '" + text + "'");
  return uint64_t(value * scale);
}

int ServeMain(int argc, char** argv) {
  struct Options {
    ServiceOptions service;
    std::string source, scene, data, token_file, tls_cert, tls_key, keep_free = "0";
  };
  auto options = std::make_shared<Options>();
  CLI::App app{"lumiere serve: the appliance, a web page and HTTP API (docs/appliance.md, docs/api.md)",
               "lumiere serve"};
  CLI::App* command = &app;
#ifdef LUMIERE_HAVE_LIBCAMERA
  command->add_option("--source", options->source, "v4l2:/dev/videoN, libcamera:N, or replay:BUNDLE")
      ->required();
#else
  command->add_option("--source", options->source, "v4l2:/dev/videoN, or replay:BUNDLE")->required();
#endif
  command->add_option("--data", options->data, "Where captures and scene versions are kept")->required();
  command->add_option("--scene", options->scene,
                      "A scene folder (scene.obj or .gltf/.glb/.ply, tags.json, camera.json) to serve; "
                      "kept as a new scene version when it differs from the newest");
  command->add_option("--listen", options->service.listen, "HOST:PORT (port 0: any free one)")
      ->capture_default_str();
  command->add_option("--token-file", options->token_file,
                      "The token clients need off loopback (default DATA/token; made when absent)");
  command->add_option("--host", options->service.hosts,
                      "A name clients reach the service by (the Host header; loopback names always)");
  command->add_option("--tls-cert", options->tls_cert, "Serve HTTPS with this certificate (PEM)");
  command->add_option("--tls-key", options->tls_key, "... and this key (PEM)");
  command
      ->add_option("--keep-free", options->keep_free,
                   "Disk to keep free under --data (e.g. 2G): the oldest finished capture goes first")
      ->capture_default_str();
  command->add_option("--size", options->service.width, "Width asked of a camera (height 3/4 of it)")
      ->capture_default_str();
  AddMaxMemoryFlag(command, &options->service.max_memory_gib);
  RefuseNonFiniteNumbers(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  // SIGTERM and SIGINT end the service (RunService polls for them): it
  // cancels its job and waits for the worker, so no watchdog ends it early.
  InstallSignalHandlers(/*watchdog=*/false);
  const std::function<bool()> interrupted = [] { return SignalReceived() != 0; };
  return RunWithExitCodes(
      [&] {
        ServiceOptions& s = options->service;
        s.source = options->source;
        s.scene = options->scene;
        s.data = options->data;
        s.token_file = options->token_file;
        s.tls_cert = options->tls_cert;
        s.tls_key = options->tls_key;
        s.keep_free = ParseSize(options->keep_free);
        s.executable = std::filesystem::read_symlink("/proc/self/exe");
        if (s.data.empty()) throw InputError("--data", "", "a folder is needed");
        // The service ends its jobs itself on SIGTERM (Jobs::Shutdown) and must
        // still write their records: the process-wide interrupt, which refuses
        // every commit after the signal (core/base/interrupt.h), is not its.
        SetInterruptCheck(nullptr);
        RunService(s, interrupted, [](const ServiceStarted& started) {
          // The token first: the "listening" line is the last that starting prints.
          if (!started.token.empty())
            std::cout << "token (shown once; kept in " << started.token_file.string()
                      << "): " << started.token << "\n";
          else if (!started.token_file.empty())
            std::cout << "clients need the token in " << started.token_file.string() << "\n";
          std::cout << "lumiere serve: listening on " << started.url << " (scene version "
                    << started.scene_version << ")\n"
                    << std::flush;
        });
        std::cout << "lumiere serve: stopped\n";
        return 0;
      },
      SignalReceived);
}

}  // namespace
}  // namespace lumiere

int main(int argc, char** argv) {
  // The service's recovery worker (service/worker.h): not a command.
  if (argc == 2 && std::string(argv[1]) == lumiere::kWorkerArgument) {
    lumiere::InstallSignalHandlers();
    return lumiere::RunWithExitCodes(
        [] { return lumiere::RunRecoverWorker([] { return lumiere::SignalReceived() != 0; }); },
        lumiere::SignalReceived);
  }
  return lumiere::ServeMain(argc, argv);
}
