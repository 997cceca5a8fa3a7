#pragma once
/// @file
/// Move-only owners of Cyclone DDS entities, errors with dds_strretcode, the domain id.

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace derivlab::dds {

/// A failed Cyclone DDS call: `what()` is "<operation>: <dds_strretcode>".
class DdsError : public std::runtime_error {
 public:
  DdsError(dds_return_t code, const std::string& operation);
  /// The (negative) Cyclone return code.
  dds_return_t code() const noexcept { return code_; }

 private:
  dds_return_t code_;
};

/// Returns `rc` when it is >= 0; throws DdsError naming `operation` otherwise.
dds_return_t Check(dds_return_t rc, const char* operation);

/// Owns one DDS entity handle; deleting it deletes its children (Cyclone semantics).
/// Move-only; the destructor never throws.
class Entity {
 public:
  Entity() = default;
  /// Takes ownership of `e`; throws DdsError(operation) when `e` is a negative return code.
  Entity(dds_entity_t e, const char* operation);
  Entity(Entity&& o) noexcept : e_(std::exchange(o.e_, 0)) {}
  Entity& operator=(Entity&& o) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity() { Reset(); }

  /// The raw handle, for C calls that do not transfer ownership. 0 when empty.
  dds_entity_t get() const noexcept { return e_; }
  explicit operator bool() const noexcept { return e_ > 0; }
  /// Deletes the entity now (no-op when empty).
  void Reset() noexcept;

 private:
  dds_entity_t e_ = 0;
};

/// Cyclone configuration fragment for a service that writes bursts, possibly from the DDS
/// receive thread (the estimator): writes are batched until Writer::Flush() (Internal/WriteBatch),
/// one packet for a burst of samples instead of one per sample; and the writer-history
/// watermarks (Internal/Watermarks) start and stay at 32 MB, so a keep-last writer, whose
/// unacknowledged bytes are bounded by depth x instances anyway (dds::EstimateHistoryDepth: 1 s
/// at 1 kHz, 64 variants about 26 MB), never throttles: a throttled write on the receive thread
/// would wait for acknowledgements that the same thread has to process.
inline constexpr const char* kBurstWriterConfig =
    "<Internal><WriteBatch>true</WriteBatch>"
    "<Watermarks><WhcHighInit>32MB</WhcHighInit><WhcHigh>32MB</WhcHigh></Watermarks></Internal>";

/// A domain participant: the root of every other entity of a process.
class Participant {
 public:
  /// Joins the domain of DERIVLAB_DOMAIN (process::DomainFromEnv(): default 0; throws
  /// std::invalid_argument for a bad value). Throws DdsError.
  Participant();
  /// Joins `domain`. With a non-empty `config_overlay` (an XML fragment such as
  /// kBurstWriterConfig) the domain is first created with the configuration of CYCLONEDDS_URI
  /// followed by the overlay; this must then be the process's first participant on that
  /// domain. Throws DdsError.
  explicit Participant(dds_domainid_t domain, const std::string& config_overlay = "");
  dds_entity_t get() const noexcept { return entity_.get(); }
  dds_domainid_t domain() const noexcept { return domain_; }

 private:
  dds_domainid_t domain_;
  Entity domain_entity_;  // only with an overlay; deleted after the participant
  Entity entity_;
};

/// A guard condition: triggered by hand (e.g. from a signal-watching thread) to wake a waitset.
class GuardCondition {
 public:
  /// Throws DdsError.
  explicit GuardCondition(const Participant& participant);
  /// Sets the trigger; thread-safe. Never throws.
  void Trigger() noexcept;
  /// Clears the trigger. Never throws.
  void Reset() noexcept;
  /// True when triggered. Never throws (false on error).
  bool triggered() const noexcept;
  dds_entity_t get() const noexcept { return entity_.get(); }

 private:
  Entity entity_;
};

/// CLOCK_REALTIME now in nanoseconds since the epoch (for pub_time_ns stamps).
long long WallTimeNs() noexcept;

/// Seconds to a dds_duration_t (ns); negative or infinite -> DDS_INFINITY.
dds_duration_t ToDuration(double seconds) noexcept;

}  // namespace derivlab::dds
