// derivlab-plant: simulates a plant at period Ts and publishes noisy measurements and ground truth.
#include "plant_node.h"

int main(int argc, char** argv) {
  using namespace derivlab;
  return service::RunMain(
      "plant", "derivlab-plant: simulate a plant, publish measurements and ground truth on DDS",
      argc, argv, [](const service::CommonFlags& flags) {
        std::unique_ptr<plant::PlantModel> model;
        auto settings = plant::LoadPlantSettings(flags.config, &model);
        settings.duration_s = flags.Duration(settings.duration_s);
        settings.name = flags.Name(settings.name, "plant");
        service::Service svc({settings.name, "plant", settings.health_period_s, "", settings.metrics});
        plant::PlantNode node(svc, settings, std::move(model));
        return node.Run();
      });
}
