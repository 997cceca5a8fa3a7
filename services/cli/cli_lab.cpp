// derivlab lab: bring a lab deployment up (launcher), and hot-swap estimator variants in a
// running lab through the estimator-control topic.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli_lab.h"
#include "command.h"
#include "derivlab/config/textproto.h"
#include "derivlab/dds/security_files.h"
#include "derivlab/lab/launcher.h"
#include "derivlab/lab/variant_control.h"
#include "derivlab/process/environment.h"
#include "derivlab/security/security.h"

namespace derivlab::cli {
namespace {

/// The CLI's flag for each member of lab::VariantRequest.
const std::map<std::string, std::string>& FlagOfField() {
  static const std::map<std::string, std::string> flags{
      {"id", "--id"},         {"estimator", "--estimator"}, {"channel", "--channel"}, {"deriv", "--deriv"},
      {"order", "--order"},   {"window_s", "--window"},     {"at", "--at"},
      {"family", "--family"}, {"alpha", "--alpha"},         {"beta", "--beta"},
      {"chain_order", "--chain-order"}, {"q", "--q"},       {"r_var", "--r-var"},
      {"levant_order", "--levant-order"}, {"lipschitz", "--lipschitz"},
      {"filter_order", "--filter-order"}, {"cutoff_hz", "--cutoff-hz"}};
  return flags;
}

/// A refused lab::VariantRequest in the words of this CLI: "variant request: order 1 is below
/// deriv 2" -> "--order 1 is below --deriv 2".
std::string InFlags(std::string message) {
  const std::string prefix = "variant request: ";
  if (message.rfind(prefix, 0) == 0) message.erase(0, prefix.size());
  std::istringstream words(message);
  std::string out, word;
  while (words >> word) {
    const std::size_t end = word.find_last_not_of(",:;");
    const auto flag = FlagOfField().find(word.substr(0, end + 1));
    if (flag != FlagOfField().end()) word = flag->second + word.substr(end + 1);
    out += (out.empty() ? "" : " ") + word;
  }
  return out;
}

struct UpArgs {
  std::string file;
  int dashboard_port = 0;
  std::optional<double> duration_s;
  std::string out;
  std::string record;
  std::string security;
  std::uint32_t metrics_base = 0;
  std::string metrics_bind = "127.0.0.1";
};

/// With `lab up --security DIR` every process runs with the identity of its role
/// (security::IdentityOfProcess: the monitor as "dashboard" when it serves the dashboard) and
/// the launcher with "launcher"; each identity's files are checked before anything starts.
/// Throws UsageError naming the process or the file.
void SecureProcess(process::ProcessSpec& p, const std::filesystem::path& dir, const std::string& base_uri,
                   bool dashboard) {
  const std::string role = security::IdentityOfProcess(p.executable, dashboard);
  if (role.empty()) {
    throw UsageError("--security " + dir.string() + ": process \"" + p.name + "\" (" + p.executable +
                     ") is none of the lab's services, so it has no identity");
  }
  try {
    dds::CheckSecurityIdentity(dir / role);
  } catch (const dds::SecurityFileError& e) {
    throw UsageError(std::string("--security: ") + e.what() +
                     (role == "dashboard" ? " (a folder made before the \"dashboard\" identity: run "
                                            "`derivlab security init` again)"
                                          : ""));
  }
  for (std::string& kv : security::EnvironmentFor(dir, role, base_uri)) p.env.push_back(std::move(kv));
}

/// The Cyclone profile this process and its children start from, before any security fragment.
std::string BaseDdsUri() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  return (uri != nullptr && *uri != '\0') ? std::string(uri) : process::DefaultDdsUri();
}

/// `--security DIR --identity NAME`: this process joins the domain as NAME. Throws UsageError.
void UseIdentity(const std::string& dir, const std::string& identity) {
  if (dir.empty()) return;
  const std::filesystem::path d = std::filesystem::absolute(dir).lexically_normal();
  try {
    dds::CheckSecurityIdentity(d / identity);
  } catch (const dds::SecurityFileError& e) {
    throw UsageError("--security " + dir + " --identity " + identity + ": " + e.what());
  }
  security::UseIdentity(d, identity);
}

void RunUp(const UpArgs& a) {
  if (a.duration_s && !(*a.duration_s > 0))
    throw UsageError("--duration " + std::to_string(*a.duration_s) + " is not a positive number of seconds");
  lab::LabPlan plan;
  try {
    plan = lab::LoadDeployment(a.file, process::SelfDir());
  } catch (const config::ConfigError& e) {
    throw UsageError(e.what());
  }
  const std::string base_uri = BaseDdsUri();
  const std::filesystem::path security_dir =
      a.security.empty() ? std::filesystem::path() : std::filesystem::absolute(a.security).lexically_normal();
  if (!a.security.empty()) {
    std::uint32_t domain = 0;
    try {
      domain = process::DomainFromEnv();
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    if (domain > 230) {
      throw UsageError("--security: DDS domain " + std::to_string(domain) +
                       " is above 230, the last one a governance document covers (DERIVLAB_DOMAIN)");
    }
    for (auto& p : plan.processes) SecureProcess(p, security_dir, base_uri, a.dashboard_port != 0);
    UseIdentity(a.security, "launcher");
    std::cout << "DDS Security on: identities from " << security_dir.string() << '\n';
  }
  lab::LaunchOptions o;
  o.duration_s = a.duration_s;
  o.out_dir = a.out;
  o.default_dds_uri = process::DefaultDdsUri();
  o.out = &std::cout;
  o.err = &std::cerr;
  if (!a.record.empty()) {
    try {
      o.companion = lab::RecorderProcess(a.record, process::SelfDir());
      o.plan_env.push_back(lab::RecordedLabEnv());
      if (!a.security.empty()) SecureProcess(*o.companion, security_dir, base_uri, false);
    } catch (const config::ConfigError& e) {
      throw UsageError(e.what());
    }
    std::cout << "recording every derivlab/* topic into "
              << std::filesystem::absolute(a.record).lexically_normal().string() << '\n';
  }
  if (a.metrics_base == 0) {
    // A DERIVLAB_METRICS_PORT exported in this shell would give every process the same port:
    // without --metrics the processes keep their configs' (an empty value is unset). Entries of
    // the deployment file itself come later and win.
    auto clear = [](process::ProcessSpec& p) {
      p.env.insert(p.env.begin(), {"DERIVLAB_METRICS_PORT=", "DERIVLAB_METRICS_BIND="});
    };
    for (auto& p : plan.processes) clear(p);
    if (o.companion) clear(*o.companion);
  } else {
    std::vector<process::ProcessSpec*> specs;
    for (auto& p : plan.processes) specs.push_back(&p);
    if (o.companion) specs.push_back(&*o.companion);
    std::vector<std::pair<std::string, std::uint16_t>> ports;
    try {
      ports = lab::AssignMetricsPorts(specs, a.metrics_base, a.metrics_bind);
    } catch (const config::ConfigError& e) {
      throw UsageError(e.what());
    }
    const std::string host = a.metrics_bind.find(':') != std::string::npos ? "[" + a.metrics_bind + "]" : a.metrics_bind;
    for (const auto& [name, port] : ports)
      std::cout << "metrics: " << name << " http://" << host << ':' << port << "/metrics\n";
    std::cout << std::flush;
  }
  if (a.dashboard_port != 0) SetDashboardPort(a.dashboard_port);
  const lab::LabResult r = lab::RunLab(plan, o);
  if (!a.record.empty()) {
    const auto out = std::filesystem::absolute(a.record).lexically_normal();
    std::cout << "lab | recording: " << out.string() << " (derivlab inspect " << out.string()
              << ")\n";
  }
  SetExitCode(r.ok() ? 0 : 1);
}

struct VariantArgs {
  lab::VariantRequest request;
  std::optional<int> deriv, order;
  std::optional<double> window_s;
  double timeout_s = 10.0;
  std::string security;
  std::string identity = "operator";
};

void RunVariant(VariantArgs& a) {
  if (!(a.timeout_s > 0)) throw UsageError("--timeout " + std::to_string(a.timeout_s) + " is not positive");
  a.request.deriv = a.deriv;
  a.request.order = a.order;
  a.request.window_s = a.window_s;
  try {
    lab::ValidateVariantRequest(a.request);
  } catch (const std::invalid_argument& e) {
    throw UsageError(InFlags(e.what()));
  }
  process::EnsureLoopbackDds();
  UseIdentity(a.security, a.identity);
  lab::VariantReply reply;
  try {
    reply = lab::SendVariantRequest(a.request, a.timeout_s);
  } catch (const std::invalid_argument& e) {  // a bad DERIVLAB_DOMAIN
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
    sub->add_option("--family", a->request.family,
                    "differentiator family: ls, jacobi, kalman, levant or butterworth "
                    "(set-variant: default keep; add-variant: default ls)");
    sub->add_option("--alpha", a->request.alpha, "jacobi: weight exponent at the oldest sample (> -1)");
    sub->add_option("--beta", a->request.beta, "jacobi: weight exponent at the newest sample (> -1)");
    sub->add_option("--chain-order", a->request.chain_order, "kalman: integrator chain order r (j+1..7)");
    sub->add_option("--q", a->request.q, "kalman: process noise intensity of x^(r) (> 0)");
    sub->add_option("--r-var", a->request.r_var, "kalman: measurement noise variance (> 0)");
    sub->add_option("--levant-order", a->request.levant_order, "levant: differentiator order n_L (j..5)");
    sub->add_option("--lipschitz", a->request.lipschitz, "levant: bound L of |x^(n_L+1)| (> 0)");
    sub->add_option("--filter-order", a->request.filter_order, "butterworth: filter order N (1..8)");
    sub->add_option("--cutoff-hz", a->request.cutoff_hz, "butterworth: cut-off frequency in Hz (below Nyquist)");
  }
  sub->add_option("--timeout", a->timeout_s, "seconds to wait for the lab's estimators and the effect")
      ->capture_default_str();
  sub->add_option("--security", a->security,
                  "DDS Security folder (derivlab security init DIR): act with an identity of it");
  sub->add_option("--identity", a->identity, "identity in --security to act as")->capture_default_str();
  sub->footer("Acts on the lab on DDS domain $DERIVLAB_DOMAIN (default 0).");
}

const bool kRegistered = RegisterCommand("lab", [](CLI::App& app) {
  CLI::App* lab = app.add_subcommand("lab", "the distributed lab: bring it up, hot-swap estimator variants, follow its events");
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
  sub->add_option("--record", up->record,
                  "record every derivlab/* topic into this MCAP file (derivlab-recorder, started "
                  "before the lab's processes and stopped after them; the streams' writers wait "
                  "for it, so that it holds every sample)");
  sub->add_option("--security", up->security,
                  "run every process with DDS Security, each with its role's identity from this "
                  "folder (derivlab security init DIR)");
  sub->add_option("--metrics", up->metrics_base,
                  "serve Prometheus /metrics from every process, on consecutive ports from this "
                  "one (in start order; printed at start)")
      ->check(CLI::Range(1, 65535));
  sub->add_option("--metrics-bind", up->metrics_bind, "address the /metrics endpoints listen on")
      ->capture_default_str();
  AddDashboardFlag(sub, up->dashboard_port);
  sub->callback([up] { RunUp(*up); });

  auto set = std::make_shared<VariantArgs>();
  set->request.action = lab::VariantRequest::Action::kChange;
  sub = lab->add_subcommand("set-variant", "change a running variant's family, its parameters, order, window or evaluation point");
  AddVariantFlags(sub, set, true);
  sub->add_option("--estimator", set->request.estimator,
                  "service name of the hosting estimator (default: whichever hosts --id; named, it "
                  "refuses an id it does not host)");
  sub->callback([set] { RunVariant(*set); });

  auto add = std::make_shared<VariantArgs>();
  add->request.action = lab::VariantRequest::Action::kAdd;
  sub = lab->add_subcommand("add-variant", "add a variant to a running estimator");
  AddVariantFlags(sub, add, true);
  sub->add_option("--estimator", add->request.estimator, "service name of the hosting estimator")->required();
  sub->callback([add] { RunVariant(*add); });

  auto rm = std::make_shared<VariantArgs>();
  rm->request.action = lab::VariantRequest::Action::kRemove;
  sub = lab->add_subcommand("remove-variant", "remove a variant from the running lab");
  AddVariantFlags(sub, rm, false);
  sub->add_option("--estimator", rm->request.estimator,
                  "service name of the hosting estimator (default: whichever hosts --id; named, it "
                  "refuses an id it does not host)");
  sub->callback([rm] { RunVariant(*rm); });

  AddLabEventsCommand(lab);
  AddLabStatusCommand(lab);
});

}  // namespace

void AddDashboardFlag(CLI::App* sub, int& port) {
  sub->add_option("--dashboard", port,
                  "serve the live dashboard (plots, variant table, control) from the lab's monitor "
                  "on 127.0.0.1:PORT; the monitor prints the address and the control token and "
                  "writes the token into its output folder (dashboard.token)")
      ->check(CLI::Range(1, 65535))
      ->option_text("PORT");
}

void SetDashboardPort(int port) {
  ::setenv("DERIVLAB_DASHBOARD_PORT", std::to_string(port).c_str(), 1);
}

}  // namespace derivlab::cli
