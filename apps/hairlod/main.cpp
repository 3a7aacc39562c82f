// hairlod: the command line. `hairlod --help` lists the commands.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "core/error.h"

namespace hairlod::app {
void addSimulateCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
}  // namespace hairlod::app

int main(int argc, char** argv) {
  CLI::App app{"hairlod: hair simulation with level-of-detail representations (Ward et al. 2003)"};
  app.require_subcommand(1);
  hairlod::app::addSimulateCommand(app);
  hairlod::app::addInfoCommand(app);
  hairlod::app::addRunCommand(app);
  hairlod::app::addRenderCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // help and version print through CLI11; a usage error is one line like every other
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "hairlod: %s (see --help)\n", e.what());
    return 2;
  } catch (const hairlod::InputError& e) {
    std::fprintf(stderr, "hairlod: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hairlod: %s\n", e.what());
    return 1;
  }
  return 0;
}
