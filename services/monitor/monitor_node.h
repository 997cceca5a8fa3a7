#pragma once
/// @file
/// derivlab-monitor's node: subscribes to ground truth, estimates (every variant, discovered
/// live) and health; feeds derivlab::monitor; prints the table every table period; writes
/// report.json, aligned.csv and the plots at the end.
///
/// Its results travel on "derivlab/variant_summary" (SummaryQos, one instance per variant):
/// each time the monitor reports (prints its table, writes report.json) it publishes every
/// variant's figures, and at its end the final ones (final_summary, the figures of the final
/// report.json) and waits for the readers' acknowledgements before it exits.
///
/// Per variant it also counts, from the estimates' DDS source timestamps, the deadline misses of
/// the variant's estimate instance (each StreamDeadlineS(Ts) without an estimate while the writer is alive is
/// one miss, as DDS counts requested-deadline-missed per instance; not counted once the plant
/// announced a regular stop in its health, so the end of a run is not a miss, while a stalled
/// plant still is), and follows the liveliness
/// of the variant's writer: the writer lives in the estimator process named in each estimate,
/// and that process's health instance (HealthQos: a sample every health period, 2 s liveliness
/// lease) tells whether it is alive. No health for `liveliness_timeout_s`, or a STOPPING health
/// sample, marks the estimator's variants "LOST"; their next estimate marks them "back".
/// (DDS instance-state notifications cannot be used for this: Cyclone drops an instance whose
/// samples were all taken when its writer goes, without an invalid sample to report it.)
/// A variant whose estimator never published health is judged by its own silence instead
/// (no estimate for `liveliness_timeout_s` while ground truth still flows). The estimate
/// reader's DDS liveliness and deadline totals are logged and go into health and the report.
/// The estimator-control topic is read too: a variant removed on purpose is "removed", neither
/// lost nor missing deadlines, and every requested change is logged beside the table.
/// The lab events are read for the plant's EVENT_REFERENCE: a plant whose ground truth is a
/// reference (a recorded log without truth) says so there, and the table, report.json
/// ("reference") and plots then name that reference instead of the truth. The config's
/// `reference`, when set, wins.
///
/// With a dashboard port (settings or DERIVLAB_DASHBOARD_PORT) it also serves the live
/// dashboard (derivlab::dashboard): the decimated truth, estimates and errors, the table's
/// figures and every service's health, and variant changes through lab::SendVariantRequest,
/// the client of `derivlab lab set-variant`; for the pendulum also the lab's events (the
/// controller's phase) and the diagnosis's fault reports with their decision statistics.
///
/// Estimates arrive per variant ("derivlab/estimate") or batched per estimator and channel
/// ("derivlab/estimate_batch"); both are read, and each batch entry is treated exactly as the
/// per-variant Estimate it stands for (same trackers, deadlines per variant from the batch's
/// source timestamp, liveliness per estimator), so the report is the same either way. An
/// estimator publishing BOTH would be counted twice: its per-variant samples show as
/// duplicates.

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "derivlab/dashboard/live_series.h"
#include "derivlab/dashboard/server.h"
#include "derivlab/monitor/monitor.h"
#include "derivlab/service/service.h"
#include "derivlab/monitor/settings.h"

namespace derivlab::monitor_service {

class MonitorNode {
 public:
  /// Creates the readers. Throws dds::DdsError or std::invalid_argument.
  MonitorNode(service::Service& svc, const monitor::MonitorSettings& settings, std::string out_dir);
  /// Runs until the duration ends or a stop is requested, then writes the outputs and prints
  /// the final table. Returns the exit code (non-zero if the report could not be written).
  int Run();

 private:
  struct VariantLink {
    long long last_rx_ns = 0;       // DDS source timestamp (wall clock) of the newest estimate
    std::uint64_t missed_in_gap = 0;  // deadline misses already counted for the current silence
    bool alive = false;
    bool removed = false;
    std::string estimator;          // the process hosting the variant (Estimate.estimator)
    dds_instance_handle_t writer = 0;  // publication handle of its newest estimate
    bool paused = false;            // the plant stopped regularly: this silence is no miss
  };
  struct EstimatorLink {
    long long last_health_ns = 0;   // wall time of its newest health sample
    bool stopping = false;          // its last health said STOPPING
  };
  void CheckLiveliness(long long now_ns);
  void MarkLost(const std::string& id, VariantLink& link, const std::string& why);
  void OnTruth(const derivlab_msg_GroundTruth& s);
  void OnEstimate(const derivlab_msg_Estimate& e, const dds::SampleInfo& info, long long rx_ns);
  /// Every entry of `b` through OnEstimate, with the batch's DDS metadata; an invalid sample
  /// (the instance disposed or its writer gone) is dealt with for each variant last seen in
  /// that estimator's batches of that channel.
  void OnBatch(const derivlab_msg_EstimateBatch& b, const dds::SampleInfo& info, long long rx_ns);
  struct VariantMetrics;
  /// What one estimate of a known variant updates (all at stable addresses).
  struct TrackRefs {
    VariantLink* link = nullptr;
    monitor::VariantTracker* tracker = nullptr;
    const monitor::TruthStore* truth = nullptr;
    VariantMetrics* metrics = nullptr;
  };
  static monitor::EstimateSample EstimateSample(const derivlab_msg_Estimate& e, long long rx_ns);
  /// The bookkeeping of one valid estimate of variant `id`: writer, tracker (unless `offered`
  /// already), metrics, liveliness and deadline misses.
  void Track(const derivlab_msg_Estimate& e, const dds::SampleInfo& info, long long rx_ns,
             const std::string& id, const TrackRefs& refs, bool offered);
  /// One entry position of a batch instance: the variant found there last, and its refs.
  struct BatchSlot {
    std::string id;
    TrackRefs refs;
  };
  /// A batch instance (estimator, channel) and the variants of its entries, by position.
  struct BatchInstance {
    std::string estimator;
    std::string channel;
    std::vector<BatchSlot> slots;
  };
  BatchInstance& BatchInstanceOf(const derivlab_msg_EstimateBatch& b);
  /// Takes whatever the truth, estimate and batch readers hold (mu_ held).
  void TakeStreams(long long rx_ns);
  /// Handles what the listeners stashed while mu_ was taken (mu_ and inbox_mu_ held).
  void HandleInbox();
  // The inbox (guarded by inbox_mu_, which is taken after mu_ or alone, never before it).
  struct StashedEstimate {
    derivlab_msg_Estimate estimate;
    dds::SampleInfo info;
    long long rx_ns;
  };
  struct StashedBatch {
    derivlab_msg_EstimateBatch batch{};  // entries point into `entries`
    std::vector<derivlab_msg_EstimateEntry> entries;
    dds::SampleInfo info;
    long long rx_ns = 0;
  };
  std::mutex inbox_mu_;
  std::vector<derivlab_msg_GroundTruth> inbox_truth_;
  std::vector<StashedEstimate> inbox_estimates_;
  std::vector<StashedBatch> inbox_batches_;  // the first inbox_batch_count_ are waiting
  std::size_t inbox_batch_count_ = 0;
  void OnHealth(const derivlab_msg_ServiceHealth& h);
  void OnControl(const derivlab_msg_EstimatorControl& c);
  void OnEvent(const derivlab_msg_LabEvent& e);
  /// What stands in for the truth: the config's `reference`, else the plant's; "" = the truth.
  const std::string& Reference() const;
  void CountSilence(long long now_ns);
  void Tick();
  nlohmann::json Extra() const;
  /// The table, headed by what the ground truth is when it is a reference.
  std::string Table(const std::vector<monitor::VariantSummary>& summaries) const;
  bool WriteReport(bool final_report, const std::vector<monitor::VariantSummary>& summaries);
  void PublishSummaries(const std::vector<monitor::VariantSummary>& summaries, bool final_summary);
  /// Starts the dashboard when a port is configured; prints its address and token and writes
  /// the token into the output folder. Throws std::runtime_error when it cannot.
  void StartDashboard();
  nlohmann::json DashboardState();
  nlohmann::json DashboardEvent();

  service::Service& svc_;
  monitor::MonitorSettings settings_;
  std::string out_dir_;
  monitor::Monitor monitor_;
  dds::Reader<derivlab_msg_GroundTruth> truth_;
  dds::Reader<derivlab_msg_Estimate> estimates_;
  // Batches (EstimateBatch): each entry is handed to OnEstimate as the Estimate it stands for.
  dds::Reader<derivlab_msg_EstimateBatch> batches_;
  dds::Reader<derivlab_msg_ServiceHealth> health_;
  dds::Reader<derivlab_msg_EstimatorControl> control_;  // to tell a removal from a loss
  dds::Reader<derivlab_msg_LabEvent> events_;  // the plant's EVENT_REFERENCE
  dds::Writer<derivlab_msg_VariantSummary> summaries_;
  std::uint64_t summary_seq_ = 0;  // reports published (derivlab_msg_VariantSummary.seq)
  std::mutex mu_;  // the readers' listeners and the waitset thread: guards everything below
  std::map<std::string, VariantLink> links_;
  // Every batch instance seen (few: one per estimator and channel), with its entries' variants.
  std::vector<BatchInstance> batch_instances_;
  std::map<std::string, nlohmann::json> services_;  // newest health per service
  std::map<std::string, EstimatorLink> estimators_;
  long long last_truth_rx_ns_ = 0;
  bool plant_stopping_ = false;     // the plant's health said STOPPING
  long long deadline_ns_;
  long long liveliness_timeout_ns_;
  long long start_ns_;
  long long last_report_ns_ = 0;
  std::string announced_reference_;  // the plant's EVENT_REFERENCE text
  bool warned_no_truth_ = false;
  bool warned_no_estimates_ = false;
  std::uint64_t truth_samples_ = 0;
  std::uint64_t truth_rejected_ = 0;
  // /metrics, per variant id: estimates received (report.json's "received") and the two hops'
  // latencies (source published -> estimate published, source published -> received here).
  struct VariantMetrics {
    prometheus::Counter* received = nullptr;
    prometheus::Histogram* estimator_hop = nullptr;
    prometheus::Histogram* end_to_end = nullptr;
  };
  VariantMetrics& MetricsOf(const std::string& id);
  std::map<std::string, VariantMetrics> variant_metrics_;
  // The dashboard (null when off). Its hooks lock mu_: destroy it without holding mu_.
  std::unique_ptr<dashboard::LiveSeries> live_;
  std::unique_ptr<dashboard::Server> dashboard_;
  nlohmann::json dashboard_table_ = nlohmann::json::array();  // the newest summaries
  bool dashboard_table_fresh_ = false;  // not yet sent in an event
  long long dashboard_table_ns_ = 0;    // when it was made (wall clock)
  void SetDashboardTable(const std::vector<monitor::VariantSummary>& summaries, long long now_ns);
  // Read only with the dashboard: the fault reports, for its pendulum view (the lab's events
  // come from events_).
  std::unique_ptr<dds::Reader<derivlab_msg_FaultReport>> fault_reports_;
  void OnLabEvent(const derivlab_msg_LabEvent& e);
  void OnFaultReport(const derivlab_msg_FaultReport& r);
  nlohmann::json Pendulum() const;
  nlohmann::json dashboard_events_ = nlohmann::json::array();   // the newest, oldest first
  std::map<std::string, nlohmann::json> dashboard_faults_;       // newest report per source
  std::string dashboard_phase_;                                  // the controller's newest mode
  bool dashboard_pendulum_fresh_ = false;
};

}  // namespace derivlab::monitor_service
