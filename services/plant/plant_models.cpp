// The plant model factory: one case per member of PlantConfig's `model` oneof.
// EXTENSION POINT: the pendulum engineer adds `case PlantConfig::kPendulum:` here.
#include <cmath>

#include "chen_plant.h"
#include "derivlab/config/textproto.h"
#include "plant.pb.h"
#include "plant_model.h"

namespace derivlab::plant {

namespace {
std::unique_ptr<PlantModel> MakeChen(const config::ChenModel& m, const std::string& file) {
  ChenParams p;
  if (m.has_a()) p.a = m.a();
  if (m.has_b()) p.b = m.b();
  if (m.has_c()) p.c = m.c();
  if (m.x0_size() != 0 && m.x0_size() != 3)
    config::FieldError(file, "chen.x0", m.x0_size(), "values given; need 3 (x1, x2, x3) or none");
  for (int i = 0; i < m.x0_size(); ++i) p.x0[i] = m.x0(i);
  for (auto [name, v] : {std::pair{"chen.a", p.a}, {"chen.b", p.b}, {"chen.c", p.c},
                         {"chen.x0[0]", p.x0[0]}, {"chen.x0[1]", p.x0[1]}, {"chen.x0[2]", p.x0[2]}}) {
    if (!std::isfinite(v)) config::FieldError(file, name, v, "is not finite");
  }
  return std::make_unique<ChenPlant>(p);
}
}  // namespace

std::unique_ptr<PlantModel> MakePlantModel(const config::PlantConfig& cfg,
                                           const std::string& file) {
  switch (cfg.model_case()) {
    case config::PlantConfig::kChen:
      return MakeChen(cfg.chen(), file);
    case config::PlantConfig::kPendulum:
      config::FieldError(file, "pendulum", "{...}", "is not implemented yet (use chen)");
    case config::PlantConfig::MODEL_NOT_SET:
      break;
  }
  config::MissingField(file, "model", "set one of: chen { ... }");
}

}  // namespace derivlab::plant
