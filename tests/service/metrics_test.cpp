// The /metrics endpoint of common/service (metrics.h): the endpoint a config and the
// environment ask for, and what a plain HTTP GET of it returns (no DDS).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "derivlab/config/textproto.h"
#include "derivlab/service/metrics.h"
#include "metrics.pb.h"

namespace derivlab::service {
namespace {

// A loopback port free now (bound to port 0, then released).
std::uint16_t FreePort() {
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

// The body of GET /metrics from 127.0.0.1:`port` (HTTP/1.0: the server closes after it).
std::string Get(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    throw std::runtime_error("connect failed");
  }
  const std::string req = "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  (void)!::write(fd, req.data(), req.size());
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  const auto body = out.find("\r\n\r\n");
  return body == std::string::npos ? out : out.substr(body + 4);
}

class MetricsEnv : public ::testing::Test {
 protected:
  void SetUp() override {
    ::unsetenv("DERIVLAB_METRICS_PORT");
    ::unsetenv("DERIVLAB_METRICS_BIND");
  }
  void TearDown() override { SetUp(); }
};

TEST_F(MetricsEnv, OffUnlessAPortIsGiven) {
  const MetricsEndpoint e = MetricsEndpointOf("svc.textproto", config::MetricsConfig{});
  EXPECT_FALSE(e.enabled());
  EXPECT_EQ(e.bind, "127.0.0.1");
}

TEST_F(MetricsEnv, ConfigPortAndBind) {
  config::MetricsConfig c;
  c.set_port(9100);
  c.set_bind("0.0.0.0");
  const MetricsEndpoint e = MetricsEndpointOf("svc.textproto", c);
  EXPECT_TRUE(e.enabled());
  EXPECT_EQ(e.port, 9100);
  EXPECT_EQ(e.bind, "0.0.0.0");
}

TEST_F(MetricsEnv, PortAbove65535NamesFileFieldAndValue) {
  config::MetricsConfig c;
  c.set_port(70000);
  try {
    MetricsEndpointOf("svc.textproto", c);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("svc.textproto"), std::string::npos) << m;
    EXPECT_NE(m.find("metrics.port"), std::string::npos) << m;
    EXPECT_NE(m.find("70000"), std::string::npos) << m;
  }
}

TEST_F(MetricsEnv, EnvironmentOverridesTheConfig) {
  config::MetricsConfig c;
  c.set_port(9100);
  ::setenv("DERIVLAB_METRICS_PORT", "9200", 1);
  ::setenv("DERIVLAB_METRICS_BIND", "::1", 1);
  const MetricsEndpoint e = MetricsEndpointOf("svc.textproto", c);
  EXPECT_EQ(e.port, 9200);
  EXPECT_EQ(e.bind, "::1");
  ::setenv("DERIVLAB_METRICS_PORT", "0", 1);  // the lab turns it off
  EXPECT_FALSE(MetricsEndpointOf("svc.textproto", c).enabled());
}

TEST_F(MetricsEnv, BadPortVariableIsNamed) {
  for (const char* bad : {"nine", "-1", "65536", "91OO"}) {
    ::setenv("DERIVLAB_METRICS_PORT", bad, 1);
    try {
      MetricsEndpointOf("svc.textproto", config::MetricsConfig{});
      ADD_FAILURE() << bad << ": no error";
    } catch (const config::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("DERIVLAB_METRICS_PORT"), std::string::npos) << m;
      EXPECT_NE(m.find(bad), std::string::npos) << m;
    }
  }
}

TEST(Metrics, ServesCountersAndHistogramsInTheTextFormat) {
  Metrics m("est-a");
  m.Counter("derivlab_estimates_published_total", "estimates", {{"variant", "m1"}}).Increment(3);
  m.Counter("derivlab_estimates_published_total", "estimates", {{"variant", "m1"}}).Increment();
  m.Histogram("derivlab_estimator_cost_seconds", "cost", {}).Observe(2e-5);
  m.Serve({FreePort(), "127.0.0.1"});
  ASSERT_NE(m.port(), 0);
  const std::string text = Get(m.port());
  EXPECT_NE(text.find("# TYPE derivlab_estimates_published_total counter"), std::string::npos) << text;
  EXPECT_NE(text.find("derivlab_estimates_published_total{service=\"est-a\",variant=\"m1\"} 4"),
            std::string::npos) << text;
  EXPECT_NE(text.find("# TYPE derivlab_estimator_cost_seconds histogram"), std::string::npos) << text;
  EXPECT_NE(text.find("derivlab_estimator_cost_seconds_count{service=\"est-a\"} 1"), std::string::npos)
      << text;
}

TEST(Metrics, ATakenPortIsRefusedWithTheAddress) {
  Metrics first("a");
  first.Serve({FreePort(), "127.0.0.1"});
  const auto port = static_cast<std::uint16_t>(first.port());
  Metrics second("b");
  try {
    second.Serve({port, "127.0.0.1"});
    FAIL() << "port " << port << " served twice";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(port)), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace derivlab::service
