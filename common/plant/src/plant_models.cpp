// The plant model factory: one case per member of PlantConfig's `model` oneof.
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "derivlab/plant/chen_plant.h"
#include "derivlab/plant/pendulum_plant.h"
#include "derivlab/plant/recorded_plant.h"
#include "derivlab/config/textproto.h"
#include "plant.pb.h"
#include "derivlab/plant/plant_model.h"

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

// The pendulum: the paper's parameters unless set; faults as configured; its own encoders per
// channel (pendulum.sensors, seed from noise.seed) instead of the node's generic sensor model.
std::unique_ptr<PlantModel> MakePendulum(const config::PlantConfig& cfg, const std::string& file) {
  const config::PendulumModel& m = cfg.pendulum();
  if (cfg.noise().sigma() != 0.0)
    config::FieldError(file, "noise.sigma", cfg.noise().sigma(),
                       "does not apply to the pendulum (it has its own encoders: set "
                       "pendulum.sensors.angle_noise_std_rad / cart_noise_std_m)");
  if (cfg.noise().quantum() != 0.0)
    config::FieldError(file, "noise.quantum", cfg.noise().quantum(),
                       "does not apply to the pendulum (it has its own encoders: set "
                       "pendulum.sensors.angle_counts_per_rev / cart_resolution_m)");
  pendulum::PlantConfig c;
  if (m.has_j_over_m_m2()) c.params.j_over_m_m2 = m.j_over_m_m2();
  if (m.has_l_m()) c.params.l_m = m.l_m();
  if (m.has_d_per_s()) c.params.d_per_s = m.d_per_s();
  if (m.has_g_m_s2()) c.params.g_m_s2 = m.g_m_s2();
  if (m.has_actuator_gain()) c.faults.actuator_gain = m.actuator_gain();
  if (m.has_x_offset_m()) c.faults.x_offset_m = m.x_offset_m();
  if (m.has_phi_offset_rad()) c.faults.phi_offset_rad = m.phi_offset_rad();
  c.initial.x_m = m.has_x0_m() ? m.x0_m() : 0.6;
  if (m.has_phi0_rad()) c.initial.phi_rad = m.phi0_rad();
  if (m.has_rail_half_length_m()) c.rail_half_length_m = m.rail_half_length_m();
  if (m.has_substeps()) c.substeps = m.substeps();
  c.ts_s = cfg.ts_s() > 0 ? cfg.ts_s() : 1e-3;
  const config::PendulumSensors& ps = m.sensors();
  pendulum::SensorSpec& sp = c.sensors;
  if (ps.has_angle_counts_per_rev()) sp.angle_counts_per_rev = ps.angle_counts_per_rev();
  if (ps.has_cart_resolution_m()) sp.cart_resolution_m = ps.cart_resolution_m();
  if (ps.has_angle_noise_std_rad()) sp.angle_noise_std_rad = ps.angle_noise_std_rad();
  if (ps.has_cart_noise_std_m()) sp.cart_noise_std_m = ps.cart_noise_std_m();
  sp.seed = cfg.noise().seed();
  if (sp.angle_counts_per_rev < 1)
    config::FieldError(file, "pendulum.sensors.angle_counts_per_rev", sp.angle_counts_per_rev, "is not >= 1");
  for (auto [name, v] : {std::pair{"pendulum.sensors.cart_resolution_m", sp.cart_resolution_m},
                         {"pendulum.sensors.angle_noise_std_rad", sp.angle_noise_std_rad},
                         {"pendulum.sensors.cart_noise_std_m", sp.cart_noise_std_m}}) {
    if (!(v >= 0.0) || !std::isfinite(v)) config::FieldError(file, name, v, "is not a finite number >= 0");
  }
  try {
    return std::make_unique<PendulumPlantModel>(c);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(file + ": pendulum: " + e.what());
  }
}
// The recorded log: columns and reference checked here, the CSV itself by RecordedPlant, whose
// errors (file:line, column, value) are prefixed with the config and the field.
std::unique_ptr<PlantModel> MakeRecorded(const config::PlantConfig& cfg, const std::string& file) {
  const config::RecordedModel& m = cfg.recorded();
  if (cfg.noise().sigma() != 0.0 || cfg.noise().quantum() != 0.0)
    config::FieldError(file, cfg.noise().sigma() != 0.0 ? "noise.sigma" : "noise.quantum",
                       cfg.noise().sigma() != 0.0 ? cfg.noise().sigma() : cfg.noise().quantum(),
                       "does not apply to a recorded log (its values are played back as recorded)");
  if (m.file().empty()) config::MissingField(file, "recorded.file", "the CSV log to play back");
  RecordedSpec spec;
  spec.file = m.file();
  if (spec.file.is_relative()) spec.file = std::filesystem::path(file).parent_path() / spec.file;
  const bool mcap = IsMcapLog(spec.file);
  if (mcap && !m.time_column().empty())
    config::FieldError(file, "recorded.time_column", m.time_column(),
                       "does not apply to an MCAP recording (its time is Measurement.t_s)");
  if (mcap && !m.truth_columns().empty())
    config::FieldError(file, "recorded.truth_columns", m.truth_columns().begin()->first,
                       "does not apply to an MCAP recording (its truth is its derivlab/ground_truth)");
  if (!mcap && !m.source().empty())
    config::FieldError(file, "recorded.source", m.source(), "applies to an MCAP recording only");
  if (m.source().size() > 31) config::FieldError(file, "recorded.source", m.source(), "is longer than 31 bytes");
  spec.source = m.source();
  if (!m.time_column().empty()) spec.time_column = m.time_column();
  if (m.channels_size() == 0) config::MissingField(file, "recorded.channels", "the columns to publish");
  if (m.channels_size() > 8) config::FieldError(file, "recorded.channels", m.channels_size(), "columns; at most 8");
  std::set<std::string> seen;
  for (const auto& c : m.channels()) {
    if (c.empty() || c.size() > 31) config::FieldError(file, "recorded.channels", c, "is not a name of 1..31 bytes");
    if (!mcap && c == spec.time_column) config::FieldError(file, "recorded.channels", c, "is the time column");
    if (!seen.insert(c).second) config::FieldError(file, "recorded.channels", c, "is listed twice");
    spec.channels.push_back(c);
  }
  for (const auto& [ch, cols] : m.truth_columns()) {
    const std::string field = "recorded.truth_columns[\"" + ch + "\"]";
    if (seen.count(ch) == 0) config::FieldError(file, field, ch, "is not one of recorded.channels");
    std::vector<std::string> list;
    std::stringstream ss(cols);
    for (std::string c; std::getline(ss, c, ',');) {
      while (!c.empty() && c.front() == ' ') c.erase(c.begin());
      while (!c.empty() && c.back() == ' ') c.pop_back();
      if (c.empty()) config::FieldError(file, field, cols, "has an empty column name");
      list.push_back(c);
    }
    if (list.empty() || list.size() > static_cast<std::size_t>(kMaxTruthDeriv))
      config::FieldError(file, field, cols, "is not 1 to 3 comma-separated columns (d1, d2, d3)");
    spec.truth_columns[ch] = list;
  }
  if (m.reference().has_order()) spec.reference_order = m.reference().order();
  if (spec.reference_order < 1 || spec.reference_order > kMaxTruthDeriv)
    config::FieldError(file, "recorded.reference.order", spec.reference_order, "is not 1..3");
  if (m.reference().has_window_s()) {
    const double w = m.reference().window_s();
    if (!(w > 0) || !std::isfinite(w)) config::FieldError(file, "recorded.reference.window_s", w, "is not positive");
    spec.reference_window_s = w;
  }
  if (m.has_rate() && (!(m.rate() >= 0) || !std::isfinite(m.rate())))
    config::FieldError(file, "recorded.rate", m.rate(), "is not 0 (as fast as possible) or a positive speed-up");
  spec.loop = m.loop();
  try {
    return std::make_unique<RecordedPlant>(spec);
  } catch (const std::exception& e) {
    throw config::ConfigError(file + ": recorded.file: " + e.what());
  }
}
}  // namespace

std::unique_ptr<PlantModel> MakePlantModel(const config::PlantConfig& cfg,
                                           const std::string& file) {
  switch (cfg.model_case()) {
    case config::PlantConfig::kChen:
      return MakeChen(cfg.chen(), file);
    case config::PlantConfig::kPendulum:
      return MakePendulum(cfg, file);
    case config::PlantConfig::kRecorded:
      return MakeRecorded(cfg, file);
    case config::PlantConfig::MODEL_NOT_SET:
      break;
  }
  config::MissingField(file, "model", "set one of: chen { ... }, pendulum { ... }, recorded { ... }");
}

}  // namespace derivlab::plant
