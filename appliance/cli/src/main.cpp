// facebooth: the booth's command line. The one error boundary of the CLI: every typed exception and every
// Result error ends here as "facebooth <command>: error: <message>" on stderr and a non-zero exit code.
#include "commands.hpp"

#include "facebooth/core/log.hpp"

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"facebooth — 3D face scanning and aesthetic-simulation booth"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("facebooth ") + FACEBOOTH_VERSION);
  facebooth::cli::GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print no progress, only warnings and errors (stderr)");
  app.add_flag("-v,--verbose", global.verbose, "Print debug messages (stderr)");
  facebooth::cli::Command run;
  facebooth::cli::addSimulateCommands(app, global, &run);
  facebooth::cli::addCalibrateCommands(app, global, &run);
  facebooth::cli::addReconstructCommand(app, global, &run);
  facebooth::cli::addLandmarksCommand(app, global, &run);
  facebooth::cli::addRegionsCommand(app, global, &run);
  facebooth::cli::addEditCommands(app, global, &run);
  facebooth::cli::addCompareCommand(app, global, &run);
  facebooth::cli::addMeasureCommand(app, global, &run);
  facebooth::cli::addMeasureSpreadCommand(app, global, &run);
  facebooth::cli::addReportCommand(app, global, &run);
  facebooth::cli::addHardwareCommands(app, &run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  facebooth::setLogLevel(global.verbose ? spdlog::level::debug
                                        : global.quiet ? spdlog::level::warn : spdlog::level::info);
  const std::string name = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
  try {
    return run();
  } catch (const std::exception& e) {
    std::cerr << "facebooth " << name << ": error: " << e.what() << "\n";
    return 1;
  }
}
