// libFuzzer harness: one config loader (chosen at build time) on arbitrary file contents. A
// loader either returns validated settings or throws config::ConfigError (whose message names
// the file); any other exception, or a crash, is a finding.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <exception>
#include <memory>
#include <string>

#include "derivlab/config/textproto.h"
#include "fuzz_support.h"

#if defined(DERIVLAB_FUZZ_ESTIMATOR)
#include "estimator_node.h"
#elif defined(DERIVLAB_FUZZ_PLANT)
#include "plant_node.h"
#elif defined(DERIVLAB_FUZZ_RECORDER)
#include "recorder_node.h"
#elif defined(DERIVLAB_FUZZ_CONTROLLER)
#include "controller_node.h"
#elif defined(DERIVLAB_FUZZ_DIAGNOSIS)
#include "diagnosis_node.h"
#elif defined(DERIVLAB_FUZZ_MONITOR)
#include "derivlab/monitor/settings.h"
#elif defined(DERIVLAB_FUZZ_DEPLOYMENT)
#include "derivlab/lab/launcher.h"
#else
#error "define the loader to fuzz (DERIVLAB_FUZZ_ESTIMATOR, ...)"
#endif

namespace {

void Load(const std::string& file) {
  using namespace derivlab;
#if defined(DERIVLAB_FUZZ_ESTIMATOR)
  (void)estimator_service::LoadEstimatorSettings(file);
#elif defined(DERIVLAB_FUZZ_PLANT)
  std::unique_ptr<plant::PlantModel> model;
  (void)plant::LoadPlantSettings(file, &model);
#elif defined(DERIVLAB_FUZZ_RECORDER)
  (void)recorder_service::LoadRecorderSettings(file);
#elif defined(DERIVLAB_FUZZ_CONTROLLER)
  (void)controller_service::LoadControllerSettings(file);
#elif defined(DERIVLAB_FUZZ_DIAGNOSIS)
  (void)diagnosis_service::LoadDiagnosisSettings(file);
#elif defined(DERIVLAB_FUZZ_MONITOR)
  (void)monitor::LoadMonitorSettings(file);
#elif defined(DERIVLAB_FUZZ_DEPLOYMENT)
  (void)lab::LoadDeployment(file, fuzz::ScratchDir() / "bin");
#endif
}

// Where the input goes. A deployment names its services' configs as "../config/NAME" and its
// executables by name: the scratch folder holds deploy/config and a bin folder of stand-ins,
// so the seeds get past those checks.
std::string InputName() {
#if defined(DERIVLAB_FUZZ_DEPLOYMENT)
  namespace fs = std::filesystem;
  const fs::path dir = derivlab::fuzz::ScratchDir();
  fs::create_directories(dir / "lab");
  fs::create_directories(dir / "bin");
  fs::copy(fs::path(DERIVLAB_SOURCE_DIR) / "deploy" / "config", dir / "config",
           fs::copy_options::overwrite_existing | fs::copy_options::recursive);
  for (const char* exe : {"derivlab-plant", "derivlab-estimator", "derivlab-monitor",
                          "derivlab-controller", "derivlab-diagnosis", "derivlab-recorder",
                          "derivlab-health"}) {
    const fs::path p = dir / "bin" / exe;
    std::ofstream(p) << "#!/bin/sh\n";
    fs::permissions(p, fs::perms::owner_all);
  }
  return "lab/deployment.textproto";
#else
  return "config.textproto";
#endif
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string name = InputName();
  const auto path = derivlab::fuzz::WriteScratch(name, data, size);
  try {
    Load(path.string());
  } catch (const derivlab::config::ConfigError& e) {
    const std::string what = e.what();
    if (what.find(path.string()) == std::string::npos)
      derivlab::fuzz::Fail("ConfigError does not name the file: " + what);
  } catch (const std::exception& e) {
    derivlab::fuzz::Fail(std::string("not a ConfigError: ") + e.what());
  }
  return 0;
}
