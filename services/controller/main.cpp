// derivlab-controller: the pendulum lab's controller (Section V-B) on DDS, in lockstep.
#include "controller_node.h"

int main(int argc, char** argv) {
  using namespace derivlab;
  return service::RunMain(
      "controller",
      "derivlab-controller: side-step, fault compensation, swing-up and LQR stabilisation of the "
      "pendulum, one ControlCommand per plant step",
      argc, argv, [](const service::CommonFlags& flags) {
        auto settings = controller_service::LoadControllerSettings(flags.config);
        settings.name = flags.Name(settings.name, "controller");
        service::Service svc({settings.name, "controller", settings.health_period_s, "", settings.metrics});
        controller_service::ControllerNode node(svc, settings);
        return node.Run(flags.Duration(settings.duration_s));
      });
}
