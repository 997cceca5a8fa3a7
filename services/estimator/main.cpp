// derivlab-estimator: hosts estimator variants on the live measurement stream.
#include "estimator_node.h"

int main(int argc, char** argv) {
  using namespace derivlab;
  return service::RunMain(
      "estimator",
      "derivlab-estimator: least-squares derivative estimator variants on the DDS measurement "
      "stream, changed at run time through the estimator-control topic",
      argc, argv, [](const service::CommonFlags& flags) {
        auto settings = estimator_service::LoadEstimatorSettings(flags.config);
        settings.name = flags.Name(settings.name, "estimator");
        // Every measurement gives one estimate per variant: send them as one burst (batched).
        service::Service svc({settings.name, "estimator", settings.health_period_s,
                              dds::kBurstWriterConfig, settings.metrics});
        estimator_service::EstimatorNode node(svc, settings);
        return node.Run(flags.Duration(settings.duration_s));
      });
}
