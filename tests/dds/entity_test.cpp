// derivlab/dds/entity.h: owning handles, errors with Cyclone's return code, the domain from the
// environment, guard conditions and the time conversions.
#include "derivlab/dds/entity.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "test_env.h"

namespace derivlab::dds {
namespace {
using testing::UseDomain;

TEST(Participant, DefaultJoinsTheDomainOfDerivlabDomainAndRefusesABadOne) {
  UseDomain(30);
  {
    Participant p;
    EXPECT_EQ(p.domain(), 30u);
  }
  setenv("DERIVLAB_DOMAIN", "seven", 1);
  try {
    Participant p;
    FAIL() << "joined a domain for DERIVLAB_DOMAIN=seven";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DERIVLAB_DOMAIN: value \"seven\""), std::string::npos) << e.what();
  }
  unsetenv("DERIVLAB_DOMAIN");
}

TEST(Dds, CreatingAnEntityOnABadParentThrowsWithTheReturnCode) {
  try {
    Entity e(dds_create_waitset(123456), "dds_create_waitset");
    FAIL() << "no exception";
  } catch (const DdsError& e) {
    EXPECT_LT(e.code(), 0);
    EXPECT_NE(std::string(e.what()).find("dds_create_waitset: "), std::string::npos);
  }
}

TEST(Check, PassesCountsThroughAndThrowsOnErrors) {
  EXPECT_EQ(Check(5, "dds_take"), 5);
  try {
    Check(DDS_RETCODE_BAD_PARAMETER, "dds_take");
    FAIL() << "no exception";
  } catch (const DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_EQ(std::string(e.what()), std::string("dds_take: ") + dds_strretcode(DDS_RETCODE_BAD_PARAMETER));
  }
}

TEST(Entity, MovingTransfersOwnershipAndResetDeletes) {
  UseDomain(179);
  Participant p;
  Entity a(dds_create_waitset(p.get()), "dds_create_waitset");
  const dds_entity_t handle = a.get();
  ASSERT_TRUE(a);
  Entity b(std::move(a));
  EXPECT_FALSE(a);  // NOLINT(bugprone-use-after-move): the moved-from handle is empty
  EXPECT_EQ(b.get(), handle);
  b.Reset();
  EXPECT_FALSE(b);
  // The handle no longer names an entity: Cyclone refuses to use it.
  EXPECT_LT(dds_waitset_attach(handle, p.get(), 0), 0);
}

TEST(GuardCondition, TriggerAndResetAreSeen) {
  UseDomain(179);
  Participant p;
  EXPECT_EQ(p.domain(), 179u);
  GuardCondition g(p);
  EXPECT_FALSE(g.triggered());
  g.Trigger();
  EXPECT_TRUE(g.triggered());
  g.Reset();
  EXPECT_FALSE(g.triggered());
}

TEST(ToDuration, SecondsToNanosecondsAndInfinityForNegative) {
  EXPECT_EQ(ToDuration(1.5), DDS_MSECS(1500));
  EXPECT_EQ(ToDuration(0.0), 0);
  EXPECT_EQ(ToDuration(-1.0), DDS_INFINITY);
  EXPECT_EQ(ToDuration(1.0 / 0.0), DDS_INFINITY);
}

TEST(WallTimeNs, IsTheRealtimeClock) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const long long now = static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
  EXPECT_NEAR(static_cast<double>(WallTimeNs() - now), 0.0, 1e9);  // within a second
}

}  // namespace
}  // namespace derivlab::dds
