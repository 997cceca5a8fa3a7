// derivlab-health: exit 0 when a derivlab service publishes fresh health in state "running".
// The containers' healthcheck (docker/docker-compose.yaml); prints one line either way.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "derivlab/version.h"
#include "health_check.h"

int main(int argc, char** argv) {
  derivlab::health::HealthCheckOptions options;
  if (const char* name = std::getenv("DERIVLAB_SERVICE_NAME")) options.service = name;
  CLI::App app{"derivlab-health: is a derivlab service healthy? Reads its health on DDS domain "
               "$DERIVLAB_DOMAIN; exit 0 = running and publishing, 1 = unhealthy, 2 = bad flag or environment"};
  app.set_version_flag("--version", std::string("derivlab-health ") + derivlab::kVersion);
  app.add_option("--service", options.service,
                 "service name (default: $DERIVLAB_SERVICE_NAME)");
  app.add_option("--timeout-s", options.timeout_s, "seconds to wait for a fresh health sample")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-age-s", options.max_age_s, "health older than this is stale (s)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (options.service.empty()) {
    std::fprintf(stderr, "error: --service not given and DERIVLAB_SERVICE_NAME not set\n");
    return 2;
  }
  try {
    const auto result = derivlab::health::CheckHealth(options);
    std::printf("%s\n", result.message.c_str());
    return result.healthy ? 0 : 1;
  } catch (const std::invalid_argument& e) {  // bad name, bad DERIVLAB_DOMAIN
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // DDS failed: unhealthy as far as anyone can tell
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
