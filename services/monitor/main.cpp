// derivlab-monitor: the live A/B comparison of estimator variants against ground truth.
#include "monitor_node.h"

int main(int argc, char** argv) {
  using namespace derivlab;
  std::string out_flag;
  return service::RunMain(
      "monitor",
      "derivlab-monitor: compare every estimator variant live against the plant's ground truth; "
      "publish each variant's figures on derivlab/variant_summary; write report.json, aligned.csv "
      "and plots at the end",
      argc, argv,
      [&](const service::CommonFlags& flags) {
        auto settings = monitor::LoadMonitorSettings(flags.config);
        settings.duration_s = flags.Duration(settings.duration_s);
        settings.name = flags.Name(settings.name, "monitor");
        const std::string out = !out_flag.empty()      ? out_flag
                                : !settings.out.empty() ? settings.out
                                                        : service::OutputDir();
        service::Service svc({settings.name, "monitor", settings.health_period_s, "",
                              service::MetricsEndpointOf(flags.config, settings.metrics_port,
                                                         settings.metrics_bind)});
        monitor_service::MonitorNode node(svc, settings, out);
        return node.Run();
      },
      [&](CLI::App& app) {
        app.add_option("--out", out_flag,
                       "output folder (default: the config's out, else $DERIVLAB_OUT, else out)");
      });
}
