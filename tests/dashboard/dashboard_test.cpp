// derivlab::dashboard without DDS or a browser: the decimated series, the POST body of a
// variant change, and the server's answers on loopback.
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <httplib.h>

#include "derivlab/dashboard/live_series.h"
#include "derivlab/dashboard/server.h"
#include "derivlab/dashboard/variant_json.h"

namespace derivlab::dashboard {
namespace {

TEST(LiveSeries, KeepsOnePointPerBucketOverTheWindow) {
  LiveSeries s(1.0, 100);  // 10 ms buckets
  for (int i = 0; i < 3000; ++i) {  // 3 s at 1 kHz
    const double t = i * 1e-3;
    const double d[2] = {t, 1.0};
    s.AddTruth("x1", static_cast<std::uint64_t>(i), t, d, 2);
    s.AddEstimate("a", "x1", 1, static_cast<std::uint64_t>(i), t, 1.5);
  }
  const auto h = s.History();
  const auto& v = h["variants"]["a"];
  EXPECT_LE(v["k"].size(), 100u);
  EXPECT_GE(v["k"].size(), 99u);
  EXPECT_EQ(h["truth"]["x1"]["k"].size(), v["k"].size());
  // The error is the estimate minus the truth of the same sample's derivative.
  EXPECT_DOUBLE_EQ(v["e"].back().get<double>(), 0.5);
  EXPECT_EQ(v["channel"], "x1");
  EXPECT_EQ(v["deriv"], 1);
}

TEST(LiveSeries, TakeNewGivesOnlyWhatCameSinceTheLastTake) {
  LiveSeries s(1.0, 100);
  for (int i = 0; i < 50; ++i) s.AddEstimate("a", "x1", 0, i, i * 1e-3, 0.0);
  EXPECT_EQ(s.TakeNew()["variants"]["a"]["k"].size(), 5u);
  EXPECT_EQ(s.TakeNew()["variants"]["a"]["k"].size(), 0u);
  for (int i = 50; i < 70; ++i) s.AddEstimate("a", "x1", 0, i, i * 1e-3, 0.0);
  EXPECT_EQ(s.TakeNew()["variants"]["a"]["k"].size(), 2u);
  // Without truth the error is unknown (null), not zero.
  EXPECT_TRUE(s.History()["variants"]["a"]["e"][0].is_null());
}

TEST(LiveSeries, RefusesAnEmptyWindow) {
  EXPECT_THROW(LiveSeries(0.0, 10), std::invalid_argument);
  EXPECT_THROW(LiveSeries(1.0, 0), std::invalid_argument);
}

TEST(VariantJson, TakesTheCliFieldsAndActions) {
  auto r = ParseVariantRequest(R"({"id": "m1", "order": 2, "window_s": 0.05})");
  EXPECT_EQ(r.id, "m1");
  EXPECT_EQ(r.action, lab::VariantRequest::Action::kChange);
  EXPECT_EQ(*r.order, 2);
  EXPECT_DOUBLE_EQ(*r.window_s, 0.05);
  r = ParseVariantRequest(R"({"id": "m1", "remove": true})");
  EXPECT_EQ(r.action, lab::VariantRequest::Action::kRemove);
  r = ParseVariantRequest(R"({"add": true, "id": "m3", "estimator": "est-m1", "channel": "x1", "window_s": 0.05})");
  EXPECT_EQ(r.action, lab::VariantRequest::Action::kAdd);
}

std::string ErrorOf(const std::string& body) {
  try {
    ParseVariantRequest(body);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(VariantJson, NamesTheBadField) {
  EXPECT_EQ(ErrorOf(R"({"id": "m1", "order": "two"})"), R"(field "order": "two" is not an integer)");
  EXPECT_EQ(ErrorOf(R"({"id": "m1", "order": 1.5})"), R"(field "order": 1.5 is not an integer)");
  EXPECT_EQ(ErrorOf(R"({"id": "m1", "ordr": 2})"), R"(unknown field "ordr")");
  EXPECT_EQ(ErrorOf(R"({"id": "m1", "window_s": "x"})"), R"(field "window_s": "x" is not a number)");
  EXPECT_NE(ErrorOf("{not json").find("the body is not JSON"), std::string::npos);
  EXPECT_EQ(ErrorOf("[1]"), "the body is not a JSON object");
  // The CLI's own validation, in the request's member names.
  EXPECT_NE(ErrorOf(R"({"id": "m1", "order": 9})").find("order 9"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"order": 2})").find("id is required"), std::string::npos);
}

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    www_ = std::filesystem::temp_directory_path() / ("derivlab-dashboard-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(www_);
    std::ofstream(www_ / "index.html") << "<!doctype html><title>t</title>";
    std::ofstream(www_ / "app.js") << "\"use strict\"; const answer = 42;";
    ServerHooks hooks;
    hooks.state = [] { return nlohmann::json{{"variants", nlohmann::json::array({{{"id", "m1"}}})}}; };
    hooks.next_event = [] { return nlohmann::json{{"tick", 1}}; };
    hooks.control = [this](const lab::VariantRequest& r) {
      ++controls_;
      lab::VariantReply reply;
      reply.delivered = true;
      if (r.order && *r.order == 3) {
        reply.refused = true;
        reply.message = "estimator e refused variant m1: no";
      } else {
        reply.confirmed = true;
        reply.message = "variant m1 changed";
      }
      return reply;
    };
    ServerOptions o;
    o.port = 0;  // any free port
    o.www_dir = www_;
    o.token = "secret";
    server_ = std::make_unique<Server>(o, hooks);
    port_ = server_->port();
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(www_);
  }
  httplib::Result Post(const std::string& body, const std::string& token) {
    httplib::Client c("127.0.0.1", port_);
    httplib::Headers h;
    if (!token.empty()) h.emplace("X-Derivlab-Token", token);
    return c.Post("/api/variants", h, body, "application/json");
  }
  std::filesystem::path www_;
  int port_ = 0;
  int controls_ = 0;
  std::unique_ptr<Server> server_;
};

TEST_F(ServerTest, ServesThePageAndTheState) {
  httplib::Client c("127.0.0.1", port_);
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<title>t</title>"), std::string::npos);
  auto st = c.Get("/api/state");
  ASSERT_TRUE(st);
  EXPECT_EQ(nlohmann::json::parse(st->body)["variants"][0]["id"], "m1");
}

// A browser accepts brotli and gzip; the state and the scripts still come as they are (no
// Content-Encoding), so that the monitor spends no CPU compressing them.
TEST_F(ServerTest, SendsTheStateAndScriptsUncompressed) {
  httplib::Client c("127.0.0.1", port_);
  c.set_decompress(false);  // see what the server sent
  const httplib::Headers accept{{"Accept-Encoding", "gzip, deflate, br"}};
  auto st = c.Get("/api/state", accept);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->status, 200);
  EXPECT_FALSE(st->has_header("Content-Encoding")) << st->get_header_value("Content-Encoding");
  EXPECT_EQ(nlohmann::json::parse(st->body)["variants"][0]["id"], "m1");
  EXPECT_EQ(st->get_header_value("Content-Type").rfind("application/json", 0), 0u);
  auto js = c.Get("/app.js", accept);
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_FALSE(js->has_header("Content-Encoding")) << js->get_header_value("Content-Encoding");
  EXPECT_EQ(js->body, "\"use strict\"; const answer = 42;");
  EXPECT_EQ(js->get_header_value("Content-Type").rfind("application/javascript", 0), 0u);
}

TEST_F(ServerTest, ControlNeedsTheToken) {
  auto r = Post(R"({"id": "m1", "order": 2})", "");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  r = Post(R"({"id": "m1", "order": 2})", "secreT");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  EXPECT_EQ(controls_, 0);
  r = Post(R"({"id": "m1", "order": 2})", "secret");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(nlohmann::json::parse(r->body)["message"], "variant m1 changed");
  EXPECT_EQ(controls_, 1);
}

TEST_F(ServerTest, BadBodiesAndRefusalsSayWhy) {
  auto r = Post(R"({"id": "m1", "order": "x"})", "secret");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(nlohmann::json::parse(r->body)["message"].get<std::string>().find("\"order\""), std::string::npos);
  EXPECT_EQ(controls_, 0);
  r = Post(R"({"id": "m1", "order": 3})", "secret");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  EXPECT_EQ(nlohmann::json::parse(r->body)["message"], "estimator e refused variant m1: no");
}

TEST_F(ServerTest, EventsStreamServerSentEvents) {
  httplib::Client c("127.0.0.1", port_);
  std::string got;
  auto r = c.Get("/api/events", [&](const char* data, std::size_t n) {
    got.append(data, n);
    return got.find("\n\n") == std::string::npos;  // stop after the first event
  });
  EXPECT_NE(got.find("data: {\"tick\":1}"), std::string::npos) << got;
}

TEST(Server, RefusesAFolderWithoutThePage) {
  ServerOptions o;
  o.port = 1;
  o.www_dir = "/nonexistent-derivlab-www";
  EXPECT_THROW(Server(o, ServerHooks{}), std::invalid_argument);
}

}  // namespace
}  // namespace derivlab::dashboard
