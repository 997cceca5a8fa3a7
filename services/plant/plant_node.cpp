#include "plant_node.h"

#include <cmath>
#include <vector>

#include "derivlab/config/textproto.h"

namespace derivlab::plant {

using config::FieldError;

PlantSettings LoadPlantSettings(const std::string& file, std::unique_ptr<PlantModel>* model) {
  const auto cfg = config::LoadTextProto<config::PlantConfig>(file);
  PlantSettings s;
  if (!cfg.name().empty()) s.name = cfg.name();
  if (s.name.size() > msg::kMaxNameLength) FieldError(file, "name", s.name, "is longer than 31 bytes");
  if (cfg.ts_s() != 0) s.ts_s = cfg.ts_s();
  if (!(s.ts_s > 0) || !std::isfinite(s.ts_s)) FieldError(file, "ts_s", s.ts_s, "is not a positive number of seconds");
  s.duration_s = cfg.duration_s();
  if (!(s.duration_s >= 0) || !std::isfinite(s.duration_s))
    FieldError(file, "duration_s", s.duration_s, "is not a non-negative number of seconds");
  s.pacing = cfg.pacing();
  s.wait_for_subscribers = cfg.wait_for_subscribers();
  s.wait_for_truth_subscribers = cfg.wait_for_truth_subscribers();
  if (cfg.start_timeout_s() != 0) s.start_timeout_s = cfg.start_timeout_s();
  if (!(s.start_timeout_s > 0)) FieldError(file, "start_timeout_s", s.start_timeout_s, "is not positive");
  s.sigma = cfg.noise().sigma();
  if (!(s.sigma >= 0) || !std::isfinite(s.sigma)) FieldError(file, "noise.sigma", s.sigma, "is not >= 0");
  s.quantum = cfg.noise().quantum();
  if (!(s.quantum >= 0) || !std::isfinite(s.quantum)) FieldError(file, "noise.quantum", s.quantum, "is not >= 0");
  s.seed = cfg.noise().seed();
  if (cfg.health_period_s() != 0) s.health_period_s = cfg.health_period_s();
  if (!(s.health_period_s > 0)) FieldError(file, "health_period_s", s.health_period_s, "is not positive");
  *model = MakePlantModel(cfg, file);
  if (model->get()->channels().size() > derivlab_msg_MAX_CHANNELS)
    FieldError(file, "model", model->get()->kind(), "has more than 8 channels");
  return s;
}

namespace {
dds::Delivery DeliveryFor(config::Pacing p) {
  return p == config::AS_FAST_AS_POSSIBLE ? dds::Delivery::kLossless : dds::Delivery::kLatest;
}
}  // namespace

PlantNode::PlantNode(service::Service& svc, const PlantSettings& settings,
                     std::unique_ptr<PlantModel> model)
    : svc_(svc),
      settings_(settings),
      model_(std::move(model)),
      sensor_(settings.sigma, settings.quantum, settings.seed),
      measurements_(svc.participant(), dds::SensorStreamQos(settings.ts_s, DeliveryFor(settings.pacing)),
                    dds::TopicTraits<derivlab_msg_Measurement>::kName,
                    svc.LogEvents("measurement writer")),
      truth_(svc.participant(), dds::SensorStreamQos(settings.ts_s, DeliveryFor(settings.pacing)),
             dds::TopicTraits<derivlab_msg_GroundTruth>::kName,
             svc.LogEvents("ground-truth writer")) {
  svc_.WatchWriter(measurements_.counters(), true);
  svc_.WatchWriter(truth_.counters());
}

bool PlantNode::WaitForSubscribers() {
  const unsigned need_m = settings_.wait_for_subscribers;
  const unsigned need_t = settings_.wait_for_truth_subscribers;
  if (need_m == 0 && need_t == 0) return true;
  svc_.log().info("waiting up to {} s for {} measurement and {} ground-truth reader(s)",
                  settings_.start_timeout_s, need_m, need_t);
  const double end = svc_.uptime_s() + settings_.start_timeout_s;
  while (!svc_.stop_requested()) {
    if (measurements_.matched() >= need_m && truth_.matched() >= need_t) return true;
    if (svc_.uptime_s() > end) {
      svc_.log().error("only {} of {} measurement and {} of {} ground-truth reader(s) matched "
                       "after {} s (start_timeout_s)",
                       measurements_.matched(), need_m, truth_.matched(), need_t,
                       settings_.start_timeout_s);
      svc_.health().startup_timeouts++;
      return false;
    }
    svc_.MaybePublishHealth();
    dds_sleepfor(DDS_MSECS(10));
  }
  return false;
}

void PlantNode::Publish(std::uint64_t k, double t_s) {
  const auto names = model_->channels();
  std::array<TruthValue, derivlab_msg_MAX_CHANNELS> truth{};
  model_->Truth(std::span<TruthValue>(truth.data(), names.size()));

  derivlab_msg_Measurement m{};
  derivlab_msg_GroundTruth g{};
  msg::SetName(m.source, settings_.name);
  msg::SetName(g.source, settings_.name);
  m.seq = g.seq = k;
  m.t_s = g.t_s = t_s;
  m.ts_s = settings_.ts_s;
  m.count = g.count = static_cast<std::uint8_t>(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    msg::SetName(m.channels[i].name, names[i]);
    m.channels[i].value = sensor_.Measure(truth[i].d[0]);
    msg::SetName(g.channels[i].name, names[i]);
    g.channels[i].count = static_cast<std::uint8_t>(truth[i].count);
    for (int j = 0; j < truth[i].count; ++j) g.channels[i].d[j] = truth[i].d[j];
  }
  // Flow control (as fast as possible): a write that stays blocked is retried until it goes
  // through or a stop is requested, so nothing is dropped.
  m.pub_time_ns = dds::WallTimeNs();
  while (!measurements_.Write(m)) {
    svc_.health().write_timeouts++;
    if (svc_.stop_requested()) return;
  }
  g.pub_time_ns = dds::WallTimeNs();
  while (!truth_.Write(g)) {
    svc_.health().write_timeouts++;
    if (svc_.stop_requested()) return;
  }
  svc_.health().samples_out++;
}

int PlantNode::Run() {
  const bool realtime = settings_.pacing != config::AS_FAST_AS_POSSIBLE;
  std::unique_ptr<Pacer> pacer;
  std::atomic<bool> stop{false};
  if (realtime) {
    pacer = std::make_unique<RealtimePacer>(settings_.ts_s, dds::StreamDeadlineS(settings_.ts_s), stop);
  } else {
    pacer = std::make_unique<FreeRunPacer>(stop);
  }
  if (!WaitForSubscribers()) return svc_.stop_requested() ? 0 : 1;

  const std::uint64_t last_k =
      settings_.duration_s > 0 ? static_cast<std::uint64_t>(std::llround(settings_.duration_s / settings_.ts_s))
                               : UINT64_MAX;
  svc_.log().info("{} plant, Ts = {} s, sigma = {}, {} pacing, {}", model_->kind(), settings_.ts_s,
                  settings_.sigma, realtime ? "real-time" : "as-fast-as-possible",
                  last_k == UINT64_MAX ? std::string("until stopped")
                                       : "for " + std::to_string(settings_.duration_s) + " s");
  svc_.health().state = derivlab_msg_SERVICE_RUNNING;
  svc_.PublishHealth();
  std::uint64_t k = 0;
  for (; k <= last_k; ++k) {
    stop = svc_.stop_requested();
    if (!pacer->WaitForStep(k)) break;
    const double t_s = static_cast<double>(k) * settings_.ts_s;
    model_->AdvanceTo(t_s);
    Publish(k, t_s);
    svc_.MaybePublishHealth();
  }
  if (pacer->overruns() > 0)
    svc_.log().warn("{} step(s) started late by more than the stream deadline; schedule re-anchored",
                    pacer->overruns());
  // The stream ended: dispose the instances (readers see NOT_ALIVE_DISPOSED and stop counting
  // deadline misses on them), and let reliable readers get everything before the writers go.
  derivlab_msg_Measurement mkey{};
  msg::SetName(mkey.source, settings_.name);
  derivlab_msg_GroundTruth gkey{};
  msg::SetName(gkey.source, settings_.name);
  measurements_.Dispose(mkey);
  truth_.Dispose(gkey);
  const bool acked = measurements_.WaitForAcks(realtime ? 2.0 : 10.0) && truth_.WaitForAcks(2.0);
  svc_.log().info("published {} samples (t = 0 .. {} s){}", svc_.health().samples_out.load(),
                  static_cast<double>(k == 0 ? 0 : k - 1) * settings_.ts_s,
                  acked ? "" : "; not every reader acknowledged them");
  svc_.PublishHealth();
  return 0;
}

}  // namespace derivlab::plant
