// `lumiere devices`: the V4L2 and libcamera cameras with their formats and
// controls (capture/devices.h).
#include <iostream>

#include "app/commands.h"
#include "capture/devices.h"
#include "cli/output.h"

namespace lumiere {

CommandRun AddDevicesCommand(CLI::App& app) {
#ifdef LUMIERE_HAVE_LIBCAMERA
  CLI::App* command =
      app.add_subcommand("devices", "List the V4L2 and libcamera cameras with their formats and controls");
#else
  CLI::App* command = app.add_subcommand("devices", "List the V4L2 cameras with their formats and controls");
#endif
  auto output = std::make_shared<OutputFlags>();
  AddOutputFlags(command, output.get(), "Print the cameras as JSON on stdout");
  return [output] {
    const nlohmann::json doc = ListCameras();
    if (output->json) {
      PrintJson(doc);
      return 0;
    }
    if (output->quiet) return 0;
    for (const auto& d : doc["v4l2"]) {
      std::cout << d["node"].get<std::string>() << ": " << d["card"].get<std::string>() << " ("
                << d["driver"].get<std::string>() << ")\n  formats:";
      for (const auto& f : d["formats"]) std::cout << " " << f.get<std::string>();
      std::cout << "\n  controls:";
      for (const auto& c : d["controls"])
        std::cout << " " << c["name"].get<std::string>() << " [" << c["min"].get<int64_t>() << ", "
                  << c["max"].get<int64_t>() << "]";
      std::cout << "\n";
    }
    if (doc["v4l2"].empty()) std::cout << "no V4L2 capture device found\n";
#ifdef LUMIERE_HAVE_LIBCAMERA
    for (const auto& c : doc["libcamera"]) {
      const std::string model = c["model"].get<std::string>();
      std::cout << c["source"].get<std::string>() << ": " << c["id"].get<std::string>()
                << (model.empty() ? "" : " (" + model + ")") << "\n  formats:";
      for (const auto& f : c["formats"]) std::cout << " " << f.get<std::string>();
      std::cout << "\n  controls:";
      for (const auto& control : c["controls"]) std::cout << " " << control.get<std::string>();
      std::cout << "\n";
    }
    if (doc["libcamera"].empty()) std::cout << "no libcamera camera found\n";
#endif
    return 0;
  };
}

}  // namespace lumiere
