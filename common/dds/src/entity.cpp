#include "derivlab/dds/entity.h"

#include "derivlab/dds/security_files.h"
#include "derivlab/process/environment.h"

#include <cmath>
#include <cstdlib>
#include <ctime>

namespace derivlab::dds {

DdsError::DdsError(dds_return_t code, const std::string& operation)
    : std::runtime_error(operation + ": " + dds_strretcode(code)), code_(code) {}

dds_return_t Check(dds_return_t rc, const char* operation) {
  if (rc < 0) throw DdsError(rc, operation);
  return rc;
}

Entity::Entity(dds_entity_t e, const char* operation) : e_(e) {
  if (e_ < 0) {
    const dds_return_t rc = e_;
    e_ = 0;
    throw DdsError(rc, operation);
  }
}

Entity& Entity::operator=(Entity&& o) noexcept {
  if (this != &o) {
    Reset();
    e_ = std::exchange(o.e_, 0);
  }
  return *this;
}

void Entity::Reset() noexcept {
  if (e_ > 0) dds_delete(e_);
  e_ = 0;
}

namespace {
Entity MakeDomain(dds_domainid_t domain, const std::string& overlay) {
  if (overlay.empty()) return Entity();
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const std::string config = (uri != nullptr && *uri != '\0') ? std::string(uri) + "," + overlay : overlay;
  return Entity(dds_create_domain(domain, config.c_str()), "dds_create_domain");
}

// With a DDS Security identity (DERIVLAB_SECURITY_IDENTITY) its files are checked first, so a
// missing, unsigned or expired file is named instead of Cyclone's bare refusal.
Entity CreateParticipant(dds_domainid_t domain) {
  const auto identity = SecurityIdentityFromEnv();
  if (identity) CheckSecurityIdentity(*identity);
  const dds_entity_t p = dds_create_participant(domain, nullptr, nullptr);
  if (p < 0 && identity) {
    throw DdsError(p, "dds_create_participant with the DDS Security identity " + identity->string() +
                          " (refused: is cert.pem signed by ca/identity_ca.pem, are the .p7s files "
                          "signed by ca/permissions_ca.pem, does governance cover the domain? "
                          "Cyclone's log has the details)");
  }
  return Entity(p, "dds_create_participant");
}
}  // namespace

Participant::Participant() : Participant(process::DomainFromEnv()) {}

Participant::Participant(dds_domainid_t domain, const std::string& config_overlay)
    : domain_(domain),
      domain_entity_(MakeDomain(domain, config_overlay)),
      entity_(CreateParticipant(domain)) {}

GuardCondition::GuardCondition(const Participant& participant)
    : entity_(dds_create_guardcondition(participant.get()), "dds_create_guardcondition") {}

void GuardCondition::Trigger() noexcept { dds_set_guardcondition(entity_.get(), true); }
void GuardCondition::Reset() noexcept { dds_set_guardcondition(entity_.get(), false); }
bool GuardCondition::triggered() const noexcept {
  bool t = false;
  if (dds_read_guardcondition(entity_.get(), &t) < 0) return false;
  return t;
}

long long WallTimeNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

dds_duration_t ToDuration(double seconds) noexcept {
  if (!(seconds >= 0.0) || !std::isfinite(seconds) || seconds > 1e9) return DDS_INFINITY;
  return static_cast<dds_duration_t>(std::llround(seconds * 1e9));
}

}  // namespace derivlab::dds
