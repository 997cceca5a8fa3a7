#pragma once
/// @file
/// derivlab-estimator's node: measurements in, one estimate per variant and measurement out,
/// variants added/changed/removed through the estimator-control topic, health published.
///
/// Every control request this estimator hosts (ADD naming it, CHANGE/REMOVE of a variant it
/// has) is answered on the estimator-control-reply topic: accepted, or refused with the reason
/// and nothing changed. A request for a channel the plant does not publish is refused, the
/// reply naming the channel and listing the known ones (the config's `channel` list plus the
/// channels of every measurement received); before any measurement and without such a list
/// it is refused as impossible to check (see idl/config/estimator.proto).
///
/// Threads: in the real-time case (`lossless: false`) measurements are handled on Cyclone's
/// receive thread (a data-available listener): the estimates leave without waking another
/// thread first, which is the estimator hop's latency. A lossless estimator's writer may block
/// in flow control, which must not happen on the receive thread (it would hold up the
/// acknowledgements the writer waits for), so it handles measurements on its waitset thread.
/// Control requests and the health tick always run on the waitset thread; `mu_` serialises them
/// with the measurement handler.

#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "derivlab/msg/validate.h"
#include "derivlab/service/service.h"
#include "estimator.pb.h"
#include "derivlab/estimator/variant_bank.h"

namespace derivlab::estimator_service {

/// Which topics carry the estimates (EstimatorConfig.publish).
enum class PublishMode {
  kPerVariant,  ///< one "derivlab/estimate" sample per variant and input sample
  kBatch,       ///< one "derivlab/estimate_batch" sample per channel and input sample
  kBoth,        ///< both
};

/// The validated estimator configuration.
struct EstimatorSettings {
  std::string name = "estimator";
  double ts_s = 1e-3;
  double sigma = 0.0;
  std::string source;  ///< "" = any plant
  double history_s = 0.2;
  bool lossless = false;
  double duration_s = 0.0;
  double health_period_s = 1.0;
  service::MetricsEndpoint metrics;  ///< GET /metrics endpoint (config field `metrics`)
  double startup_timeout_s = 5.0;
  std::vector<estimator::VariantSpec> variants;
  /// The plant's channels from the config ("channel"; empty: learnt from measurements only).
  std::vector<std::string> channels;
  /// How measurement times relate to their numbers: kLogged for a recorded source.
  msg::SampleClock clock = msg::SampleClock::kGrid;
  PublishMode publish = PublishMode::kPerVariant;
};

/// Loads and validates `file`; throws config::ConfigError naming the file, field and value
/// (e.g. `est.textproto: field "variant[0].order": value 0 is below deriv 1`).
EstimatorSettings LoadEstimatorSettings(const std::string& file);

class EstimatorNode {
 public:
  /// Creates the variants, readers and writers. Throws dds::DdsError.
  EstimatorNode(service::Service& svc, const EstimatorSettings& settings);
  /// Runs until stopped or `duration_s` (> 0) elapsed; returns the exit code.
  int Run(double duration_s);

 private:
  void OnMeasurements();
  void OnControl();
  void Handle(const derivlab_msg_Measurement& m);
  void Apply(const derivlab_msg_EstimatorControl& c);
  void Reply(const derivlab_msg_EstimatorControl& c, const std::string& refusal);
  /// The Estimate of output `o` for input `m` (pub_time_ns stamped now).
  derivlab_msg_Estimate EstimateOf(const derivlab_msg_Measurement& m,
                                   const estimator::VariantOutput& o) const;
  /// Writes `sample`; a write blocked by flow control is retried off the receive thread and
  /// counted (write_timeouts) and dropped on it. True when written.
  template <class W, class T>
  bool WriteOrCount(W& writer, const T& sample);
  /// One EstimateBatch per channel of `outputs_` (entries in the bank's order).
  void PublishBatches(const derivlab_msg_Measurement& m);
  void Tick();
  /// "m1 on x1: j=1 kalman r=2 q=10000 r_var=0.0001" for the log.
  std::string Describe(const estimator::VariantSpec& s) const;

  service::Service& svc_;
  EstimatorSettings settings_;
  estimator::VariantBank bank_;
  dds::Reader<derivlab_msg_Measurement> measurements_;
  dds::Reader<derivlab_msg_EstimatorControl> control_;
  dds::Writer<derivlab_msg_Estimate> estimates_;
  dds::Writer<derivlab_msg_EstimatorControlReply> replies_;
  std::optional<dds::Writer<derivlab_msg_EstimateBatch>> batches_;  // publish BATCH or BOTH
  std::mutex mu_;                       // guards everything below and bank_
  const bool on_receive_thread_;        // measurements handled in the data-available listener
  std::vector<estimator::VariantOutput> outputs_;  // scratch, reused
  struct BatchState {
    derivlab_msg_EstimateBatch sample{};              // estimator and channel set once
    std::vector<derivlab_msg_EstimateEntry> entries;  // scratch, reused
    std::vector<prometheus::Counter*> counters;       // the entries' published counters
    std::uint64_t seq = 0;                            // batches written on this channel
  };
  std::map<std::string, BatchState, std::less<>> batch_by_channel_;
  // The channels a request may name: the config's list plus every channel measured so far.
  std::set<std::string, std::less<>> known_channels_;
  bool got_data_ = false;
  bool warned_ts_ = false;
  bool hinted_clock_ = false;  // a grid-clock refusal of a time a log could have was explained
  bool startup_timeout_reported_ = false;
  // /metrics: estimates published per variant id, and the compute cost of one measurement.
  std::map<std::string, prometheus::Counter*, std::less<>> published_;
  // What output i of the bank publishes to, found once per variant (not per estimate).
  struct OutputSlot {
    const estimator::VariantSpec* spec = nullptr;
    std::string id;
    prometheus::Counter* published = nullptr;
    BatchState* batch = nullptr;  // publish BATCH or BOTH
  };
  std::vector<OutputSlot> slots_;
  OutputSlot& SlotOf(std::size_t i);
  prometheus::Histogram* cost_ = nullptr;
};

}  // namespace derivlab::estimator_service
