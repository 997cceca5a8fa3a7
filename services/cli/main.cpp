// derivlab: least-squares derivative estimation from the command line.
#include <cstdio>
#include <exception>
#include <map>

#include "command.h"
#include "derivlab/version.h"

namespace derivlab::cli {
namespace {
std::map<std::string, CommandFactory>& Registry() {
  static std::map<std::string, CommandFactory> registry;
  return registry;
}
int& ExitCode() {
  static int code = 0;
  return code;
}
}  // namespace

bool RegisterCommand(const std::string& name, CommandFactory factory) {
  Registry().emplace(name, std::move(factory));
  return true;
}
void SetExitCode(int code) { ExitCode() = code; }

}  // namespace derivlab::cli

int main(int argc, char** argv) {
  using namespace derivlab::cli;
  CLI::App app{"derivlab: derivatives of noisy sampled signals by least-squares polynomial "
               "fits (Mai & Hillermeier), and a lab to compare estimators"};
  app.set_version_flag("--version", std::string("derivlab ") + derivlab::kVersion);
  app.require_subcommand(1);
  for (auto& [name, factory] : Registry()) factory(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and friends exit 0 with their text; a bad flag gets one line that names it.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "error: %s (see --help)\n", e.what());
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return ExitCode();
}
