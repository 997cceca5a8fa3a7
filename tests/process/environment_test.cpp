// process/environment.h: the DDS domain, the loopback profile and a child's environment.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "derivlab/process/environment.h"

namespace derivlab::process {
namespace {

namespace fs = std::filesystem;

/// Sets (or unsets, with nullopt) a variable for one test and restores it after.
class ScopedEnv {
 public:
  ScopedEnv(std::string name, std::optional<std::string> value) : name_(std::move(name)) {
    if (const char* v = std::getenv(name_.c_str())) before_ = v;
    if (value) setenv(name_.c_str(), value->c_str(), 1);
    else unsetenv(name_.c_str());
  }
  ~ScopedEnv() {
    if (before_) setenv(name_.c_str(), before_->c_str(), 1);
    else unsetenv(name_.c_str());
  }

 private:
  std::string name_;
  std::optional<std::string> before_;
};

TEST(DomainFromEnv, ReadsTheVariableAndDefaultsToZero) {
  {
    ScopedEnv e("DERIVLAB_DOMAIN", "17");
    EXPECT_EQ(DomainFromEnv(), 17u);
  }
  {
    ScopedEnv e("DERIVLAB_DOMAIN", "232");
    EXPECT_EQ(DomainFromEnv(), 232u);
  }
  {
    ScopedEnv e("DERIVLAB_DOMAIN", "");
    EXPECT_EQ(DomainFromEnv(), 0u);
  }
  ScopedEnv e("DERIVLAB_DOMAIN", std::nullopt);
  EXPECT_EQ(DomainFromEnv(), 0u);
}

TEST(DomainFromEnv, RefusesABadValueNamingTheVariableAndTheValue) {
  for (const std::string bad : {"seven", "-1", "233", "12x", "1.5", "99999999999999999999999"}) {
    ScopedEnv e("DERIVLAB_DOMAIN", bad);
    try {
      DomainFromEnv();
      ADD_FAILURE() << "accepted DERIVLAB_DOMAIN=" << bad;
    } catch (const std::invalid_argument& err) {
      EXPECT_EQ(std::string(err.what()), "DERIVLAB_DOMAIN: value \"" + bad + "\" is not a domain id 0..232");
    }
  }
}

TEST(FindLoopbackDdsUri, FindsTheRepositoryProfileAboveABuildFolder) {
  const std::string uri = FindLoopbackDdsUri(DERIVLAB_BIN_DIR);
  EXPECT_EQ(uri, "file://" + (fs::path(DERIVLAB_SOURCE_DIR) / "deploy/cyclonedds/loopback.xml").string());
  EXPECT_EQ(FindLoopbackDdsUri("/"), "");
}

TEST(SelfDir, IsTheFolderOfTheTestExecutable) {
  EXPECT_TRUE(fs::equivalent(SelfDir(), DERIVLAB_BIN_DIR));
}

TEST(EnsureLoopbackDds, SetsTheRepositoryProfileOnlyWhenTheUserHasNone) {
  const std::string repo = "file://" + (fs::path(DERIVLAB_SOURCE_DIR) / "deploy/cyclonedds/loopback.xml").string();
  EXPECT_EQ(DefaultDdsUri(), repo);  // found above build/bin
  {
    ScopedEnv e("CYCLONEDDS_URI", std::nullopt);
    EnsureLoopbackDds();
    EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), repo);
  }
  {
    ScopedEnv e("CYCLONEDDS_URI", "");
    EnsureLoopbackDds();
    EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), repo);
  }
  ScopedEnv e("CYCLONEDDS_URI", "file:///mine.xml");
  EnsureLoopbackDds();
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), "file:///mine.xml");
}

TEST(ChildEnvironment, InheritsThenDefaultsThenExtrasWin) {
  ScopedEnv uri("CYCLONEDDS_URI", std::nullopt);
  ScopedEnv kept("DERIVLAB_TEST_KEPT", "yes");
  ScopedEnv over("DERIVLAB_TEST_OVER", "old");
  const auto env = ChildEnvironment({"DERIVLAB_TEST_OVER=new", "=nameless", "NOEQUALS"}, "file:///d.xml", "/out");
  auto has = [&](const std::string& kv) { return std::find(env.begin(), env.end(), kv) != env.end(); };
  EXPECT_TRUE(has("DERIVLAB_TEST_KEPT=yes"));
  EXPECT_TRUE(has("DERIVLAB_TEST_OVER=new"));
  EXPECT_FALSE(has("DERIVLAB_TEST_OVER=old"));
  EXPECT_TRUE(has("CYCLONEDDS_URI=file:///d.xml"));
  EXPECT_TRUE(has("DERIVLAB_OUT=/out"));
  EXPECT_TRUE(std::is_sorted(env.begin(), env.end()));
  for (const auto& kv : env) EXPECT_NE(kv.front(), '=') << kv;
  // No default and none inherited: no CYCLONEDDS_URI at all (not an empty one).
  const auto bare = ChildEnvironment({}, "");
  for (const auto& kv : bare) EXPECT_NE(kv.rfind("CYCLONEDDS_URI=", 0), 0u) << kv;
  for (const auto& kv : bare) EXPECT_NE(kv.rfind("DERIVLAB_OUT=", 0), 0u) << kv;
}

}  // namespace
}  // namespace derivlab::process
