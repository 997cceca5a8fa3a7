// derivlab-diagnosis: fault diagnosis of the pendulum's diagnostic side-step (Section V-B).
#include "diagnosis_node.h"

int main(int argc, char** argv) {
  using namespace derivlab;
  return service::RunMain(
      "diagnosis",
      "derivlab-diagnosis: residuals r1, r2 of the side-step from DDS estimates, fault isolation "
      "and sizing, published as a FaultReport",
      argc, argv, [](const service::CommonFlags& flags) {
        auto settings = diagnosis_service::LoadDiagnosisSettings(flags.config);
        settings.name = flags.Name(settings.name, "diagnosis");
        service::Service svc({settings.name, "diagnosis", settings.health_period_s, "", settings.metrics});
        diagnosis_service::DiagnosisNode node(svc, settings);
        return node.Run(flags.Duration(settings.duration_s));
      });
}
