// derivlab lab: bring a lab deployment up (launcher), and hot-swap estimator variants in a
// running lab through the estimator-control topic.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "command.h"
#include "derivlab/config/textproto.h"
#include "derivlab/launch/launcher.h"
#include "derivlab/launch/variant_control.h"

namespace derivlab::cli {
namespace {

namespace fs = std::filesystem;

/// The loopback Cyclone DDS profile of this checkout: deploy/cyclonedds/loopback.xml found
/// above the executable (build/bin -> repo), else the one the build was configured with.
std::string DefaultDdsUri() {
  for (fs::path dir = launch::SelfDir(); !dir.empty(); dir = dir.parent_path()) {
    const fs::path p = dir / "deploy/cyclonedds/loopback.xml";
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return "file://" + p.string();
    if (dir == dir.root_path()) break;
  }
#ifdef DERIVLAB_DEFAULT_DDS_URI
  return DERIVLAB_DEFAULT_DDS_URI;
#else
  return "";
#endif
}

/// Tools started from here use the loopback profile unless the user chose one.
void EnsureDdsUri() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') return;
  const std::string def = DefaultDdsUri();
  if (!def.empty()) setenv("CYCLONEDDS_URI", def.c_str(), 1);
}

struct UpArgs {
  std::string file;
  std::optional<double> duration_s;
  std::string out;
};

void RunUp(const UpArgs& a) {
  if (a.duration_s && !(*a.duration_s > 0))
    throw UsageError("--duration " + std::to_string(*a.duration_s) + " is not a positive number of seconds");
  launch::LabPlan plan;
  try {
    plan = launch::LoadDeployment(a.file, launch::SelfDir());
  } catch (const config::ConfigError& e) {
    throw UsageError(e.what());
  }
  launch::LaunchOptions o;
  o.duration_s = a.duration_s;
  o.out_dir = a.out;
  o.default_dds_uri = DefaultDdsUri();
  o.out = &std::cout;
  o.err = &std::cerr;
  const launch::LabResult r = launch::RunLab(plan, o);
  SetExitCode(r.ok() ? 0 : 1);
}

struct VariantArgs {
  launch::VariantRequest request;
  std::optional<int> deriv, order;
  std::optional<double> window_s;
  double timeout_s = 10.0;
};

void RunVariant(VariantArgs& a) {
  if (!(a.timeout_s > 0)) throw UsageError("--timeout " + std::to_string(a.timeout_s) + " is not positive");
  a.request.deriv = a.deriv;
  a.request.order = a.order;
  a.request.window_s = a.window_s;
  EnsureDdsUri();
  launch::VariantReply reply;
  try {
    reply = launch::SendVariantRequest(a.request, a.timeout_s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (reply.confirmed) {
    std::cout << reply.message << '\n';
  } else {
    std::cerr << "error: " << reply.message << '\n';
    SetExitCode(1);
  }
}

void AddVariantFlags(CLI::App* sub, const std::shared_ptr<VariantArgs>& a, bool full) {
  sub->add_option("--id", a->request.id, "variant id")->required();
  if (full) {
    sub->add_option("--order", a->order, "polynomial order M");
    sub->add_option("--window", a->window_s, "window length T in seconds (a whole number of Ts)");
    sub->add_option("--at", a->request.at, "evaluation point: end, center, or seconds after the oldest sample");
    sub->add_option("--deriv", a->deriv, "derivative j");
    sub->add_option("--channel", a->request.channel, "measurement channel, e.g. x1");
  }
  sub->add_option("--timeout", a->timeout_s, "seconds to wait for the lab's estimators and the effect")
      ->capture_default_str();
  sub->footer("Acts on the lab on DDS domain $DERIVLAB_DOMAIN (default 0).");
}

const bool kRegistered = RegisterCommand("lab", [](CLI::App& app) {
  CLI::App* lab = app.add_subcommand("lab", "the distributed lab: bring it up, hot-swap estimator variants");
  lab->require_subcommand(1);

  auto up = std::make_shared<UpArgs>();
  CLI::App* sub = lab->add_subcommand(
      "up", "start every process of a deployment file (e.g. deploy/lab/chen-ab.textproto), prefix "
            "their output with their names, stop them on Ctrl-C or after --duration; exit 1 if "
            "any failed");
  sub->add_option("file", up->file, "deployment file (protobuf text format, idl/config/launch.proto)")
      ->required();
  sub->add_option("--duration", up->duration_s, "seconds to run (default: the file's duration_s)");
  sub->add_option("--out", up->out, "output folder, passed to the services as DERIVLAB_OUT");
  sub->callback([up] { RunUp(*up); });

  auto set = std::make_shared<VariantArgs>();
  set->request.action = launch::VariantRequest::Action::kChange;
  sub = lab->add_subcommand("set-variant", "change a running variant's order, window or evaluation point");
  AddVariantFlags(sub, set, true);
  sub->callback([set] { RunVariant(*set); });

  auto add = std::make_shared<VariantArgs>();
  add->request.action = launch::VariantRequest::Action::kAdd;
  sub = lab->add_subcommand("add-variant", "add a variant to a running estimator");
  AddVariantFlags(sub, add, true);
  sub->add_option("--estimator", add->request.estimator, "service name of the hosting estimator")->required();
  sub->callback([add] { RunVariant(*add); });

  auto rm = std::make_shared<VariantArgs>();
  rm->request.action = launch::VariantRequest::Action::kRemove;
  sub = lab->add_subcommand("remove-variant", "remove a variant from the running lab");
  AddVariantFlags(sub, rm, false);
  sub->callback([rm] { RunVariant(*rm); });
});

}  // namespace
}  // namespace derivlab::cli
