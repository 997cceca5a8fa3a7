// derivlab-recorder: every derivlab/* topic of the lab into one MCAP file.
#include <filesystem>

#include "recorder_node.h"

int main(int argc, char** argv) {
  using namespace derivlab;
  std::string out_flag;
  return service::RunMain(
      "recorder",
      "derivlab-recorder: record every derivlab/* DDS topic (CDR as on the wire, with the IDL "
      "of each type) into an MCAP file that derivlab inspect and Foxglove open",
      argc, argv,
      [&](const service::CommonFlags& flags) {
        auto settings = recorder_service::LoadRecorderSettings(flags.config);
        settings.duration_s = flags.Duration(settings.duration_s);
        settings.name = flags.Name(settings.name, "recorder");
        const std::filesystem::path out = recorder_service::RecordingPath(
            !out_flag.empty() ? std::filesystem::path(out_flag)
            : !settings.out.empty()
                ? std::filesystem::path(settings.out)
                : std::filesystem::path(service::OutputDir()) / "recording.mcap",
            settings.keep_existing);
        service::Service svc({settings.name, "recorder", settings.health_period_s, "", settings.metrics});
        recorder_service::RecorderNode node(svc, settings, out);
        return node.Run();
      },
      [&](CLI::App& app) {
        app.add_option("--out", out_flag,
                       "MCAP file to write (default: the config's out, else recording.mcap in "
                       "$DERIVLAB_OUT, else in out)");
      });
}
