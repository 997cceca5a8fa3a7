// DDS Security end to end: the folder `derivlab security init` makes, a secured Chen A/B lab,
// participants without credentials or with read-only permissions, expired and unsigned
// permissions. Real processes on loopback DDS.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/qos.h"
#include "derivlab/dds/security_files.h"
#include "derivlab/dds/topic.h"
#include "derivlab/mcap/reader.h"
#include "derivlab/msg/topics.h"
#include "derivlab/security/security.h"
#include "lab_harness.h"

namespace derivlab {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string BaseUri() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  return uri ? uri : "";
}

/// A security folder of this test's own (ctest runs the tests of this file in parallel).
const fs::path& SecurityDir() {
  static const fs::path dir = [] {
    const fs::path scratch =
        labtest::ScratchDir(std::string("security-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const fs::path d = scratch / "sec";
    auto [code, out] = labtest::RunToEnd({labtest::Bin("derivlab"), "security", "init", d.string()}, 120,
                                         scratch / "init.log");
    EXPECT_EQ(code, 0) << out;
    return d;
  }();
  return dir;
}

/// argv that runs `argv` as `identity` of `dir` (through env(1)).
std::vector<std::string> As(const fs::path& dir, const std::string& identity, std::vector<std::string> argv) {
  std::vector<std::string> full = {"/usr/bin/env"};
  for (auto& kv : security::EnvironmentFor(dir, identity, BaseUri())) full.push_back(kv);
  full.insert(full.end(), argv.begin(), argv.end());
  return full;
}

std::map<std::string, std::uint64_t> Counts(const fs::path& file) {
  const mcap::Recording r = mcap::ReadFile(file);
  std::map<std::string, std::uint64_t> c;
  for (const auto& m : r.messages) {
    if (const auto* ch = r.ChannelOf(m)) ++c[ch->topic];
  }
  return c;
}

const nlohmann::json* Variant(const nlohmann::json& report, const std::string& id) {
  for (const auto& v : report.at("variants"))
    if (v.at("id") == id) return &v;
  return nullptr;
}

TEST(SecurityInit, MakesDocumentsThatOpensslVerifiesAndTheCommittedProfile) {
  const fs::path& dir = SecurityDir();
  const fs::path log = labtest::ScratchDir("security-init") / "verify.log";
  for (const std::string id : {"plant", "estimator", "monitor", "operator", "observer"}) {
    auto [c1, o1] = labtest::RunToEnd({"/usr/bin/openssl", "verify", "-CAfile", (dir / "ca/identity_ca.pem").string(),
                                       (dir / id / "cert.pem").string()}, 60, log);
    EXPECT_EQ(c1, 0) << id << ": " << o1;
    auto [c2, o2] = labtest::RunToEnd({"/usr/bin/openssl", "smime", "-verify", "-in", (dir / id / "permissions.p7s").string(),
                                       "-CAfile", (dir / "ca/permissions_ca.pem").string(), "-out", "/dev/null"},
                                      60, log);
    EXPECT_EQ(c2, 0) << id << ": " << o2;
    EXPECT_NO_THROW(dds::CheckSecurityIdentity(dir / id)) << id;
  }
  auto [c3, o3] = labtest::RunToEnd({"/usr/bin/openssl", "smime", "-verify", "-in", (dir / "governance.p7s").string(),
                                     "-CAfile", (dir / "ca/permissions_ca.pem").string(), "-out", "/dev/null"},
                                    60, log);
  EXPECT_EQ(c3, 0) << o3;
  // The subject the permissions grant is the certificate's own (most specific first).
  auto [c4, o4] = labtest::RunToEnd({"/usr/bin/openssl", "x509", "-noout", "-subject", "-nameopt", "RFC2253", "-in",
                                     (dir / "controller/cert.pem").string()}, 60, log);
  EXPECT_EQ(c4, 0);
  EXPECT_NE(o4.find("CN=controller,O=derivlab"), std::string::npos) << o4;
  EXPECT_NE(Slurp(dir / "controller/permissions.xml").find("<subject_name>CN=controller,O=derivlab</subject_name>"),
            std::string::npos);
  // Only the operator role may write estimator control, only the controller commands.
  EXPECT_NE(Slurp(dir / "operator/permissions.xml").find("<topic>derivlab/estimator_control</topic>"), std::string::npos);
  EXPECT_EQ(Slurp(dir / "monitor/permissions.xml").find("<topic>derivlab/estimator_control</topic>"), std::string::npos);
  EXPECT_EQ(Slurp(dir / "observer/permissions.xml").find("<publish>"), std::string::npos);
  // The committed compose/deployment profile is the one init writes.
  EXPECT_EQ(Slurp(DERIVLAB_SOURCE_DIR "/deploy/cyclonedds/lab-secure.xml"), Slurp(dir / "cyclonedds-secure.xml"));
  // A second init into the same folder refuses to overwrite it.
  auto [c5, o5] = labtest::RunToEnd({labtest::Bin("derivlab"), "security", "init", dir.string()}, 60, log);
  EXPECT_NE(c5, 0);
  EXPECT_NE(o5.find(dir.string() + ": exists and is not empty"), std::string::npos) << o5;
}

TEST(SecurityInit, RefusedNamesAndDaysLeaveNoFolderBehind) {
  const fs::path scratch = labtest::ScratchDir("security-init-refused");
  const fs::path log = scratch / "init.log";
  struct Case {
    std::vector<std::string> flags;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--operator", "plant"}, "--operator \"plant\" is a role's identity already"},
      {{"--operator", "alice", "--operator", "alice"}, "--operator \"alice\" is given twice"},
      {{"--operator", "Bad Name"}, "--operator \"Bad Name\": use lower-case letters"},
      {{"--operator", "ca"}, "--operator \"ca\" is the CAs' folder"},
      {{"--days", "0"}, "--days 0 is not a number of days in (0, 36500]"},
      {{"--days", "1e9"}, "--days 1e+09 is not a number of days in (0, 36500]"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const fs::path dir = scratch / ("sec" + std::to_string(i++));
    fs::remove_all(dir);
    std::vector<std::string> argv = {labtest::Bin("derivlab"), "security", "init", dir.string()};
    argv.insert(argv.end(), c.flags.begin(), c.flags.end());
    auto [code, out] = labtest::RunToEnd(argv, 60, log);
    EXPECT_NE(code, 0) << c.message;
    EXPECT_NE(out.find(c.message), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir)) << c.message << ": the refused init wrote " << dir;
  }
}

TEST(SecureLab, RunsAndKeepsParticipantsWithoutCredentialsOut) {
  labtest::UseDomain(201);
  const fs::path& sec = SecurityDir();
  const fs::path dir = labtest::ScratchDir("secure-lab");
  labtest::Process lab({labtest::Bin("derivlab"), "lab", "up", DERIVLAB_SOURCE_DIR "/deploy/lab/chen-ab.textproto",
                        "--duration", "14", "--out", (dir / "out").string(), "--security", sec.string()},
                       dir / "lab.log");
  // Two recorders beside it: one with no credentials, one with the recorder's identity.
  // No duration: they record until the lab has ended and they are stopped, however slowly the
  // secured participants match.
  const auto rec_cfg = [&](const std::string& name) {
    return labtest::WriteFile(dir, name + ".textproto", "name: \"" + name + "\"\n").string();
  };
  labtest::Process stranger({labtest::Bin("derivlab-recorder"), "--config", rec_cfg("stranger"), "--out",
                             (dir / "stranger.mcap").string()},
                            dir / "stranger.log");
  labtest::Process member(As(sec, "recorder", {labtest::Bin("derivlab-recorder"), "--config", rec_cfg("member"),
                                                "--out", (dir / "member.mcap").string()}),
                          dir / "member.log");
  // The operator's variant change is accepted: the lab's estimators are up and answering.
  auto [c3, o3] = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "set-variant", "--id", "m2", "--order", "3",
                                     "--timeout", "60", "--security", sec.string(), "--identity", "operator"},
                                    120, dir / "set-operator.log");
  EXPECT_EQ(c3, 0) << o3;
  // Then, without credentials, no estimator sees the request; the read-only identity may not
  // write it.
  auto [c1, o1] = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "set-variant", "--id", "m1", "--order", "3",
                                     "--timeout", "6"}, 60, dir / "set-none.log");
  EXPECT_NE(c1, 0) << o1;
  // (The stranger's recorder reads estimator control too: the request may reach it, never an
  // estimator.)
  EXPECT_TRUE(o1.find("no estimator is listening") != std::string::npos ||
              o1.find("no estimate of variant m1 showed it") != std::string::npos)
      << o1;
  auto [c2, o2] = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "set-variant", "--id", "m1", "--order", "3",
                                     "--timeout", "6", "--security", sec.string(), "--identity", "observer"},
                                    60, dir / "set-observer.log");
  EXPECT_NE(c2, 0) << o2;
  EXPECT_NE(o2.find("Not Allowed By Security"), std::string::npos) << o2;

  ASSERT_TRUE(lab.Wait(240)) << lab.Log();
  ASSERT_EQ(lab.exit_code(), 0) << lab.Log();
  stranger.Signal(SIGTERM);
  member.Signal(SIGTERM);
  ASSERT_TRUE(stranger.Wait(60)) << stranger.Log();
  ASSERT_TRUE(member.Wait(60)) << member.Log();
  EXPECT_EQ(stranger.exit_code(), 0) << stranger.Log();
  EXPECT_EQ(member.exit_code(), 0) << member.Log();

  const auto report = nlohmann::json::parse(Slurp(dir / "out/report.json"));
  const auto* m1 = Variant(report, "m1");
  const auto* m2 = Variant(report, "m2");
  ASSERT_TRUE(m1 && m2) << report.dump();
  EXPECT_GT(m1->at("received").get<int>(), 0);
  EXPECT_EQ(m1->at("order").get<int>(), 1) << "a change without operator credentials was applied";
  EXPECT_EQ(m2->at("order").get<int>(), 3) << "the operator's change was not applied";

  const auto outside = Counts(dir / "stranger.mcap");
  const auto inside = Counts(dir / "member.mcap");
  // (It does see the other participant without credentials: the refused set-variant's request.)
  for (const char* topic : {"derivlab/measurement", "derivlab/ground_truth", "derivlab/estimate",
                            "derivlab/estimator_control_reply", "derivlab/variant_summary"}) {
    EXPECT_EQ(outside.count(topic) ? outside.at(topic) : 0u, 0u) << topic << " reached a participant without credentials";
  }
  // It did record: the other participant without credentials, the refused request's writer.
  EXPECT_GT(outside.count("derivlab/estimator_control") ? outside.at("derivlab/estimator_control") : 0u, 0u);
  EXPECT_GT(inside.count("derivlab/measurement") ? inside.at("derivlab/measurement") : 0u, 0u);
  EXPECT_GT(inside.count("derivlab/estimate") ? inside.at("derivlab/estimate") : 0u, 0u);
}

TEST(SecureParticipant, ReadOnlyIdentityCannotCreateCommandOrControlWriters) {
  const fs::path& sec = SecurityDir();
  security::UseIdentity(sec, "observer");
  dds::Participant p(202);
  try {
    dds::Writer<derivlab_msg_ControlCommand> w(p, dds::CommandQos(0.1));
    ADD_FAILURE() << "a read-only identity created a control-command writer";
  } catch (const dds::DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) << e.what();
  }
  try {
    dds::Writer<derivlab_msg_EstimatorControl> w(p, dds::ControlQos());
    ADD_FAILURE() << "a read-only identity created an estimator-control writer";
  } catch (const dds::DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) << e.what();
  }
  // Reading is allowed.
  EXPECT_NO_THROW(dds::Reader<derivlab_msg_Measurement> r(p, dds::SensorStreamQos(0.001)));
}

// Without the dashboard the monitor runs as "monitor", which reads estimator control but may
// not write it; serving the dashboard it runs as "dashboard", which may.
TEST(SecureParticipant, OnlyTheDashboardsMonitorIdentityWritesEstimatorControl) {
  const fs::path& sec = SecurityDir();
  EXPECT_EQ(security::IdentityOfProcess("/usr/bin/derivlab-monitor", false), "monitor");
  EXPECT_EQ(security::IdentityOfProcess("/usr/bin/derivlab-monitor", true), "dashboard");
  EXPECT_EQ(security::IdentityOfProcess("/usr/bin/derivlab-estimator", true), "estimator");
  labtest::UseDomain(116);
  // The dashboard's identity may create the writer (a process of its own, before this one takes
  // the monitor's: one identity per process); no estimator runs on this domain to answer.
  auto [code, out] = labtest::RunToEnd(
      As(sec, "dashboard", {labtest::Bin("derivlab"), "lab", "set-variant", "--id", "nobody", "--order", "2",
                            "--timeout", "2"}),
      60, labtest::ScratchDir("dashboard-identity") / "set.log");
  EXPECT_NE(code, 0) << out;
  EXPECT_EQ(out.find("Not Allowed By Security"), std::string::npos) << out;
  EXPECT_NE(out.find("no estimator is listening"), std::string::npos) << out;
  security::UseIdentity(sec, "monitor");
  dds::Participant monitor(116);
  try {
    dds::Writer<derivlab_msg_EstimatorControl> w(monitor, dds::ControlQos());
    ADD_FAILURE() << "the monitor's identity created an estimator-control writer";
  } catch (const dds::DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) << e.what();
  }
  EXPECT_NO_THROW(dds::Reader<derivlab_msg_EstimatorControl> r(monitor, dds::ControlQos()));
}

// A loopback port free now (bound to port 0, then released).
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// `lab up --security DIR --dashboard PORT`: the page's variant change goes through (as the
// operator), and the estimator's variant changes.
TEST(SecureDashboard, ChangesAVariantFromThePage) {
  labtest::UseDomain(115);
  const fs::path& sec = SecurityDir();
  const fs::path dir = labtest::ScratchDir("secure-dashboard");
  const int port = FreePort();
  labtest::Process lab({labtest::Bin("derivlab"), "lab", "up", DERIVLAB_SOURCE_DIR "/deploy/lab/chen-ab.textproto",
                        "--duration", "40", "--out", (dir / "out").string(), "--security", sec.string(),
                        "--dashboard", std::to_string(port)},
                       dir / "lab.log");
  const fs::path token_file = dir / "out" / "dashboard.token";
  for (int i = 0; i < 1200 && !fs::exists(token_file) && lab.running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(fs::exists(token_file)) << lab.Log();
  std::string token = Slurp(token_file);
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r')) token.pop_back();

  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(60, 0);
  const httplib::Headers h{{"X-Derivlab-Token", token}};
  // 504: the request was not seen in time (the secured estimators still matching): again.
  auto post = [&] { return c.Post("/api/variants", h, R"({"id": "m1", "order": 2})", "application/json"); };
  httplib::Result r = post();
  for (int attempt = 1; attempt < 4 && r && r->status == 504; ++attempt) r = post();
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(nlohmann::json::parse(r->body).value("ok", false), true) << r->body;

  ASSERT_TRUE(lab.Wait(240)) << lab.Log();
  ASSERT_EQ(lab.exit_code(), 0) << lab.Log();
  const auto report = nlohmann::json::parse(Slurp(dir / "out/report.json"));
  const auto* m1 = Variant(report, "m1");
  ASSERT_TRUE(m1) << report.dump();
  EXPECT_EQ(m1->at("order").get<int>(), 2) << "the page's change was not applied";
}

TEST(SecureService, ExpiredOrUnsignedPermissionsStopItAtStartNamingTheFile) {
  labtest::UseDomain(203);  // should a check let the plant through, not beside anyone's lab
  const fs::path dir = labtest::ScratchDir("secure-bad");
  const fs::path sec = dir / "sec";
  fs::remove_all(sec);
  fs::copy(SecurityDir(), sec, fs::copy_options::recursive);
  const fs::path perm = sec / "plant" / "permissions.xml";
  std::string xml = Slurp(perm);
  xml = std::regex_replace(xml, std::regex("<not_after>[^<]*</not_after>"), "<not_after>2020-01-01T00:00:00</not_after>");
  labtest::WriteFile(perm.parent_path(), "permissions.xml", xml);
  auto [cs, os] = labtest::RunToEnd({labtest::Bin("derivlab"), "security", "sign", sec.string()}, 60, dir / "sign.log");
  ASSERT_EQ(cs, 0) << os;
  const std::vector<std::string> plant = {labtest::Bin("derivlab-plant"), "--config",
                                          DERIVLAB_SOURCE_DIR "/deploy/config/plant-chen.textproto"};
  auto [c1, o1] = labtest::RunToEnd(As(sec, "plant", plant), 60, dir / "expired.log");
  EXPECT_NE(c1, 0) << o1;
  EXPECT_NE(o1.find((sec / "plant/permissions.p7s").string() + ": expired: valid until 2020-01-01T00:00:00"),
            std::string::npos) << o1;
  // lab up checks every identity before it starts anything.
  auto [c2, o2] = labtest::RunToEnd({labtest::Bin("derivlab"), "lab", "up", DERIVLAB_SOURCE_DIR "/deploy/lab/chen-ab.textproto",
                                     "--duration", "5", "--security", sec.string()}, 60, dir / "lab-expired.log");
  EXPECT_EQ(c2, 2) << o2;
  EXPECT_NE(o2.find("plant/permissions.p7s: expired"), std::string::npos) << o2;
  // Unsigned: the plain XML where the signed document belongs.
  fs::copy_file(perm, sec / "plant" / "permissions.p7s", fs::copy_options::overwrite_existing);
  auto [c3, o3] = labtest::RunToEnd(As(sec, "plant", plant), 60, dir / "unsigned.log");
  EXPECT_NE(c3, 0) << o3;
  EXPECT_NE(o3.find((sec / "plant/permissions.p7s").string() + ": not signed"), std::string::npos) << o3;
}

}  // namespace
}  // namespace derivlab
