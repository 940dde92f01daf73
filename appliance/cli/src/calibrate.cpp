// `facebooth calibrate`: registered here once its module exists.
#include "commands.hpp"

namespace facebooth::cli {

void addCalibrateCommands(CLI::App& /*app*/, const GlobalOptions& /*global*/, Command* /*run*/) {}

}  // namespace facebooth::cli
