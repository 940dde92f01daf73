// `facebooth compare`: registered here once its module exists.
#include "commands.hpp"

namespace facebooth::cli {

void addCompareCommand(CLI::App& /*app*/, const GlobalOptions& /*global*/, Command* /*run*/) {}

}  // namespace facebooth::cli
