#include "derivlab/dds/qos.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <utility>

#include "derivlab/dds/entity.h"

namespace derivlab::dds {

Qos::Qos() : q_(dds_create_qos()) {
  if (q_ == nullptr) throw std::bad_alloc();
}
Qos::Qos(const Qos& o) : Qos() { dds_copy_qos(q_, o.q_); }
Qos& Qos::operator=(const Qos& o) {
  if (this != &o) dds_copy_qos(q_, o.q_);
  return *this;
}
Qos::Qos(Qos&& o) noexcept : q_(std::exchange(o.q_, nullptr)) {}
Qos& Qos::operator=(Qos&& o) noexcept {
  std::swap(q_, o.q_);
  return *this;
}
Qos::~Qos() {
  if (q_ != nullptr) dds_delete_qos(q_);
}

Qos& Qos::Reliable(double max_blocking_s) {
  dds_qset_reliability(q_, DDS_RELIABILITY_RELIABLE, ToDuration(max_blocking_s));
  return *this;
}
Qos& Qos::BestEffort() {
  dds_qset_reliability(q_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::KeepLast(int depth) {
  dds_qset_history(q_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::KeepAll() {
  dds_qset_history(q_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::ResourceLimits(int max_samples, int max_instances, int max_per_instance) {
  dds_qset_resource_limits(q_, max_samples, max_instances, max_per_instance);
  return *this;
}
Qos& Qos::Volatile() {
  dds_qset_durability(q_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::TransientLocal() {
  dds_qset_durability(q_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::LateJoinersGetAll(int max_samples) {
  dds_qset_durability_service(q_, 0, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED, max_samples,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::Deadline(double period_s) {
  dds_qset_deadline(q_, ToDuration(period_s));
  return *this;
}
Qos& Qos::LivelinessAutomatic(double lease_s) {
  dds_qset_liveliness(q_, DDS_LIVELINESS_AUTOMATIC, ToDuration(lease_s));
  return *this;
}
Qos& Qos::NoAutoDispose() {
  dds_qset_writer_data_lifecycle(q_, false);
  return *this;
}

Qos& Qos::UserData(const std::string& tag) {
  dds_qset_userdata(q_, tag.data(), tag.size());
  return *this;
}

double StreamDeadlineS(double ts_s) { return std::max(10.0 * ts_s, 0.05); }

namespace {
Qos StreamQos(double ts_s, Delivery delivery, int latest_depth) {
  Qos q;
  q.Volatile().LivelinessAutomatic(1.0);
  // ts_s <= 0: no deadline requested, so a reader matches writers of any rate.
  if (ts_s > 0) q.Deadline(StreamDeadlineS(ts_s));
  if (delivery == Delivery::kLossless) {
    // Flow control: keep everything, block the writer (up to 10 s per write) while the slowest
    // reader's cache is full.
    q.Reliable(10.0).KeepAll().ResourceLimits(kReaderMaxSamples);
  } else {
    q.Reliable(0.1).KeepLast(latest_depth);
  }
  return q;
}

// Reliable (a blocked write gives up after `max_blocking_s`), transient-local, the newest
// sample per key, 2 s automatic liveliness: state that late joiners need.
Qos NewestPerKeyQos(double max_blocking_s) {
  Qos q;
  q.Reliable(max_blocking_s).KeepLast(1).TransientLocal().LivelinessAutomatic(2.0);
  return q;
}
}  // namespace

Qos SensorStreamQos(double ts_s, Delivery delivery) { return StreamQos(ts_s, delivery, kLatestDepth); }
int EstimateHistoryDepth(double ts_s) {
  if (!(ts_s > 0)) return kMinEstimateDepth;
  // Clamped in double before the cast (a tiny ts_s would overflow int).
  const double depth = std::min(std::ceil(kEstimateRepairS / ts_s), static_cast<double>(kReaderMaxSamples));
  return std::max(kMinEstimateDepth, static_cast<int>(depth));
}

Qos EstimateQos(double ts_s, Delivery delivery) {
  return StreamQos(ts_s, delivery, EstimateHistoryDepth(ts_s));
}

Qos EstimateBatchQos(double ts_s, Delivery delivery) {
  return StreamQos(ts_s, delivery, kMinEstimateDepth);
}

Qos CommandQos(double deadline_s) {
  Qos q;
  q.Reliable(1.0).KeepAll().ResourceLimits(kReaderMaxSamples).Volatile().Deadline(deadline_s)
      .LivelinessAutomatic(kCommandLeaseS);
  return q;
}

Qos ControlQos() { return NewestPerKeyQos(1.0); }

Qos SummaryQos() { return NewestPerKeyQos(1.0); }

Qos EventQos() {
  Qos q;
  q.Reliable(1.0).KeepAll().ResourceLimits(kReaderMaxSamples).TransientLocal()
      .LateJoinersGetAll(kReaderMaxSamples).LivelinessAutomatic(2.0);
  return q;
}

Qos HealthQos(double period_s) {
  Qos q = NewestPerKeyQos(0.1);
  if (period_s > 0) q.Deadline(3.0 * period_s);
  return q;
}

}  // namespace derivlab::dds
