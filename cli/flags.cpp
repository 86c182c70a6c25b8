#include "cli/flags.h"

#include <cmath>
#include <cstdlib>
#include <string>

namespace lumiere {

void RefuseNonFiniteNumbers(CLI::App* app) {
  static const CLI::Validator kFinite(
      [](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end != value.c_str() && !std::isfinite(v))
          return "a finite number is expected, not '" + value + "'";
        return "";
      },
      "", "finite");
  for (CLI::Option* option : app->get_options())
    if (option->get_type_name().rfind("FLOAT", 0) == 0) option->check(kFinite);
  for (CLI::App* command : app->get_subcommands({})) RefuseNonFiniteNumbers(command);
}

void AddMaxMemoryFlag(CLI::App* command, double* gib) {
  command
      ->add_option("--max-memory", *gib,
                   "GiB the radiosity's form factors (or the hierarchy's links) may take; a larger mesh is "
                   "refused before it is built (docs/reliability.md)")
      ->check(CLI::Range(0.01, 1024.0))
      ->capture_default_str();
}

}  // namespace lumiere
