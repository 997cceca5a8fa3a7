#pragma once
/// @file
/// DDS QoS: an owning value type and THE named presets every derivlab topic uses.
///
/// Reader and writer of a topic must use the same preset with the same argument, so that the
/// request/offer pairs (reliability, durability, deadline, liveliness) match. Summary:
///
/// | preset                      | reliability | durability      | history          | deadline          | liveliness lease |
/// |-----------------------------|-------------|-----------------|------------------|-------------------|------------------|
/// | SensorStreamQos(Ts, d)      | reliable    | volatile        | last 1000 / all  | StreamDeadline(Ts)| 1 s automatic    |
/// | EstimateQos(Ts, d)          | reliable    | volatile        | last 1 s / all   | StreamDeadline(Ts)| 1 s automatic    |
/// | EstimateBatchQos(Ts, d)     | reliable    | volatile        | last 32 / all    | StreamDeadline(Ts)| 1 s automatic    |
/// | CommandQos(deadline)        | reliable    | volatile        | keep all         | `deadline`        | 1 s automatic    |
/// | ControlQos()                | reliable    | transient-local | keep last 1/key  | none              | 2 s automatic    |
/// | HealthQos(period)           | reliable    | transient-local | keep last 1/key  | 3 x period        | 2 s automatic    |
/// | EventQos()                  | reliable    | transient-local | keep all         | none              | 2 s automatic    |
/// | SummaryQos()                | reliable    | transient-local | keep last 1/key  | none              | 2 s automatic    |
///
/// "d" is a Delivery: kLatest never blocks a writer (a reader more than 1000 samples behind, 1 s
/// of samples per variant for estimates (EstimateHistoryDepth), loses the oldest); kLossless is
/// keep-all with flow control (the writer blocks while a reader's cache is full, up to 10 s),
/// for as-fast-as-possible runs where nothing may drop.
/// Stream READERS pass kLossless (keep-all with a bounded cache of kReaderMaxSamples) whatever
/// the writer does, so they never throw away what a writer sends; history is not an
/// offered/requested policy, so a kLatest writer matches them.

#include <dds/dds.h>

#include <string>

namespace derivlab::dds {

/// Owns a dds_qos_t; copyable value type with chainable setters. Never throws except
/// std::bad_alloc from the constructor.
class Qos {
 public:
  Qos();
  Qos(const Qos& o);
  Qos& operator=(const Qos& o);
  Qos(Qos&& o) noexcept;
  Qos& operator=(Qos&& o) noexcept;
  ~Qos();

  /// Reliable delivery; a blocked write gives up after `max_blocking_s`.
  Qos& Reliable(double max_blocking_s = 0.1);
  Qos& BestEffort();
  /// Keep the newest `depth` samples per instance.
  Qos& KeepLast(int depth);
  /// Keep every sample (bounded by ResourceLimits).
  Qos& KeepAll();
  /// At most `max_samples` in the cache (all instances); -1 = unlimited.
  Qos& ResourceLimits(int max_samples, int max_instances = -1, int max_per_instance = -1);
  Qos& Volatile();
  /// Late-joining readers get the writer's kept samples (its history).
  Qos& TransientLocal();
  /// With TransientLocal(): late-joining readers get every sample the writer keeps (at most
  /// `max_samples`), not only the newest per instance (Cyclone's durability-service history,
  /// which defaults to keep-last 1).
  Qos& LateJoinersGetAll(int max_samples);
  /// Each instance gets a new sample at least every `period_s` seconds.
  Qos& Deadline(double period_s);
  /// Automatic liveliness: the writer is alive while its process runs, checked every lease_s.
  Qos& LivelinessAutomatic(double lease_s);
  /// Keep instances registered after the writer is gone (no auto-dispose on unregister).
  Qos& NoAutoDispose();
  /// Sets the USER_DATA policy to `tag`: matched peers see it (MatchesReaderTagged).
  Qos& UserData(const std::string& tag);

  const dds_qos_t* get() const noexcept { return q_; }

 private:
  dds_qos_t* q_;
};

/// The USER_DATA of derivlab-recorder's readers: writers whose every sample must be recorded
/// wait for a matched reader with it (Writer::WaitForTaggedReader) before their first write.
inline constexpr const char* kRecorderTag = "derivlab-recorder";

/// How a stream writer behaves when a reader falls behind.
enum class Delivery {
  kLatest,    ///< never block the writer; a reader too far behind loses the oldest samples
  kLossless,  ///< keep-all + flow control: the writer waits for the slowest reader
};

/// Samples a stream reader may hold before it pushes back (flow control) on the writer.
inline constexpr int kReaderMaxSamples = 4096;
/// History depth per instance of a kLatest sensor-stream writer (one instance per plant).
inline constexpr int kLatestDepth = 1000;
/// How long a kLatest estimate writer keeps an unacknowledged sample for its readers (s): the
/// time Cyclone's reliability protocol may take to repair a lost packet (heartbeat, NACK,
/// retransmission, each of which may be lost again). At 20 % packet loss each way a repair
/// round succeeds about half the time, so the history spans many rounds: a sample overwritten
/// before its repair is lost for good (a sequence gap at the reader).
inline constexpr double kEstimateRepairS = 1.0;
/// The fewest samples a kLatest estimate writer keeps per instance (slow streams).
inline constexpr int kMinEstimateDepth = 32;
/// History depth per instance (one instance per variant) of a kLatest estimate writer for a
/// stream sampled every `ts_s` seconds: kEstimateRepairS of samples (1000 at 1 kHz), at least
/// kMinEstimateDepth. The writer never blocks for it: a keep-last history
/// replaces its oldest sample. Only unacknowledged samples occupy memory (Cyclone drops a
/// volatile writer's acknowledged samples at once), so the depth costs memory only while a
/// reader lags or a packet is being repaired; the bound, for a reader that stopped answering
/// until its lease ends, is depth x variants x ~0.4 kB (2 variants at 1 kHz: 0.8 MB; 64: 26 MB).
/// `ts_s` <= 0: kMinEstimateDepth.
int EstimateHistoryDepth(double ts_s);

/// The deadline of a sensor/estimate stream with sampling period `ts_s`: 10 x Ts, at least
/// 50 ms. A "small multiple of Ts" with room for scheduling jitter on a loaded 2-core machine,
/// so that only a real stall (a stopped plant) counts as a miss.
double StreamDeadlineS(double ts_s);

/// Measurements and ground truth of a plant sampling every `ts_s` seconds. Writer side
/// `delivery` as described above; readers pass kLossless. `ts_s` <= 0 sets no deadline: for a
/// reader that does not know the rate (tools), it matches writers of any rate.
Qos SensorStreamQos(double ts_s, Delivery delivery = Delivery::kLatest);
/// Estimates of variants fed by a stream sampled every `ts_s` seconds (same shape, same
/// `ts_s` <= 0 rule).
Qos EstimateQos(double ts_s, Delivery delivery = Delivery::kLatest);
/// Batched estimates (one sample per estimator, channel and input sample; one instance per
/// estimator and channel) of variants fed by a stream sampled every `ts_s` seconds: the shape
/// and deadline of EstimateQos, so that each estimator's batch instance is late exactly when
/// its variants' per-variant instances would be. A kLatest writer keeps kMinEstimateDepth
/// batches per instance (32 ms at 1 kHz), not EstimateQos's second: a deeper batch history
/// made a CPU-starved monitor lag and lose more at 256 variants (measured), so under heavy
/// packet loss the per-variant topic is the one that arrives complete.
Qos EstimateBatchQos(double ts_s, Delivery delivery = Delivery::kLatest);
/// Control commands: reliable, keep-all, with the given deadline (s) between commands, and
/// automatic liveliness with a kCommandLeaseS lease, so that a lockstep plant notices a killed
/// controller long before the participant lease (Cyclone's default 10 s). How Cyclone (0.10)
/// honours a writer's automatic lease shorter than the participant's: the writer's participant
/// sends a liveliness message (PMD) every 0.8 x the shortest automatic lease of its writers, and
/// the reader's side renews that lease on every message from that participant; once it runs
/// out, the matched reader's writer turns not alive (liveliness-changed) while it stays matched
/// until the participant lease ends. A killed controller's command writer is therefore not alive
/// within kCommandLeaseS (1 s) of the kill; service::PeerWatch adds its grace (1 s) before the
/// plant ends (tests/plant/plant_node_test.cpp measures it end to end).
Qos CommandQos(double deadline_s);
/// The automatic liveliness lease of CommandQos writers (s).
inline constexpr double kCommandLeaseS = 1.0;
/// Estimator control (and fault reports): reliable, transient-local, the newest sample per key,
/// so that a late joiner gets the current configuration while the writer lives.
Qos ControlQos();
/// Service health published every `period_s`: newest per service, late joiners get it,
/// deadline 3 x period so that a silent service is noticed. A reader requesting period P
/// matches services publishing at most every P; `period_s` <= 0 requests no deadline (matches
/// every service).
Qos HealthQos(double period_s);
/// Lab events (phase changes, fault decisions, the end of a run): reliable, transient-local,
/// every sample kept (a few dozen per run), so that a reader that joins late, or reads after
/// the writer's service ended its run but before it exited, still gets all of them in order.
Qos EventQos();
/// Results a service republishes as they change, one instance per thing summarised (the
/// monitor's figures per variant): reliable, transient-local, the newest sample per key, so
/// that a reader that joins late gets the current summary of every instance while the writer
/// lives, and one that reads rarely finds only the newest. A writer never blocks on a slow
/// reader (keep-last replaces its older sample).
Qos SummaryQos();

}  // namespace derivlab::dds
