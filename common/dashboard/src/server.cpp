#include "derivlab/dashboard/server.h"

#include <chrono>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <httplib.h>

#include "derivlab/dashboard/variant_json.h"

namespace derivlab::dashboard {
namespace {

constexpr std::size_t kRecentEvents = 64;

// With a charset parameter cpp-httplib does not compress a response: it compresses only the
// bare types "application/json", "application/javascript" and text/*, with brotli at its
// highest quality when the browser accepts it, which took the monitor 0.3 s of CPU for one
// /api/state of 8 variants. The page is served on loopback or a LAN, where compressing buys
// nothing.
constexpr const char* kJson = "application/json; charset=utf-8";
constexpr const char* kJavaScript = "application/javascript; charset=utf-8";

void Answer(httplib::Response& res, int status, bool ok, const std::string& message) {
  res.status = status;
  res.set_content(nlohmann::json{{"ok", ok}, {"message", message}}.dump(), kJson);
}

// Compares without an early exit, so the time taken says nothing about the token.
bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

std::string RandomToken() {
  std::random_device rd;
  std::string out;
  char buf[9];
  for (int i = 0; i < 4; ++i) {
    std::snprintf(buf, sizeof buf, "%08x", static_cast<unsigned>(rd()));
    out += buf;
  }
  return out;
}

Server::Server(ServerOptions options, ServerHooks hooks)
    : options_(std::move(options)), hooks_(std::move(hooks)), http_(std::make_unique<httplib::Server>()) {
  if (options_.token.empty()) options_.token = RandomToken();
  if (!std::filesystem::exists(options_.www_dir / "index.html"))
    throw std::invalid_argument("dashboard: no index.html in " + options_.www_dir.string() +
                                " (the page's files are installed with the build)");
  if (!(options_.event_rate_hz > 0)) throw std::invalid_argument("dashboard: event_rate_hz is not positive");
  httplib::Server& s = *http_;
  s.set_mount_point("/", options_.www_dir.string());
  s.set_file_extension_and_mimetype_mapping("js", kJavaScript);
  s.set_default_headers({{"Cache-Control", "no-store"}, {"X-Content-Type-Options", "nosniff"}});

  s.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(hooks_.state().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), kJson);
  });

  s.Get("/api/events", [this](const httplib::Request&, httplib::Response& res) {
    std::uint64_t seen;
    {
      std::lock_guard lock(mu_);
      seen = event_seq_;
    }
    res.set_header("Cache-Control", "no-store");
    ++listeners_;
    res.set_chunked_content_provider("text/event-stream", [this, seen](std::size_t, httplib::DataSink& sink) mutable {
      std::unique_lock lock(mu_);
      cv_.wait_for(lock, std::chrono::seconds(1), [&] { return stopping_ || event_seq_ > seen; });
      if (stopping_) {
        lock.unlock();
        sink.done();
        return true;
      }
      std::string out;
      for (const auto& [seq, text] : recent_) {
        if (seq > seen) out += text;
      }
      seen = event_seq_;
      lock.unlock();
      if (out.empty()) out = ": keep-alive\n\n";
      return sink.write(out.data(), out.size());
    }, [this](bool) { --listeners_; });
  });

  s.Post("/api/variants", [this](const httplib::Request& req, httplib::Response& res) {
    if (!SameToken(req.get_header_value("X-Derivlab-Token"), options_.token)) {
      Answer(res, 403, false, "the control token is missing or wrong (header X-Derivlab-Token; "
                              "the token is printed at start and written beside the report)");
      return;
    }
    lab::VariantRequest r;
    try {
      r = ParseVariantRequest(req.body);
    } catch (const std::invalid_argument& e) {
      Answer(res, 400, false, e.what());
      return;
    }
    std::lock_guard lock(control_mu_);
    lab::VariantReply reply;
    try {
      reply = hooks_.control(r);
    } catch (const std::exception& e) {
      Answer(res, 500, false, e.what());
      return;
    }
    if (reply.confirmed) Answer(res, 200, true, reply.message);
    else if (reply.refused) Answer(res, 409, false, reply.message);
    else Answer(res, 504, false, reply.message);
  });

  if (options_.port == 0) {
    options_.port = s.bind_to_any_port(options_.address);
    if (options_.port <= 0)
      throw std::runtime_error("dashboard: cannot listen on " + options_.address + " (any port)");
  } else if (!s.bind_to_port(options_.address, options_.port)) {
    throw std::runtime_error("dashboard: cannot listen on " + options_.address + ":" +
                             std::to_string(options_.port) + " (in use, or not an address of this machine)");
  }
  http_thread_ = std::thread([this] { http_->listen_after_bind(); });
  // Until it listens, stop() would not end it: the destructor could not join it.
  for (int i = 0; i < 5000 && !http_->is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  event_thread_ = std::thread([this] { EventLoop(); });
}

Server::~Server() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (event_thread_.joinable()) event_thread_.join();
  http_->stop();
  if (http_thread_.joinable()) http_thread_.join();
}

std::string Server::url() const {
  return "http://" + options_.address + ":" + std::to_string(options_.port) + "/";
}

std::uint64_t Server::events() const {
  std::lock_guard lock(mu_);
  return event_seq_;
}

void Server::EventLoop() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / options_.event_rate_hz));
  auto next = std::chrono::steady_clock::now();
  std::unique_lock lock(mu_);
  while (!stopping_) {
    next += period;
    if (cv_.wait_until(lock, next, [this] { return stopping_; })) break;
    // A late tick (a loaded machine) does not make up for lost ones in a burst.
    if (std::chrono::steady_clock::now() > next + period) next = std::chrono::steady_clock::now();
    if (listeners_.load() == 0) continue;  // nobody listens: the points wait for the next one
    lock.unlock();
    std::string text;
    try {
      text = "data: " + hooks_.next_event().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n\n";
    } catch (const std::exception& e) {
      text = "event: error\ndata: " + nlohmann::json(e.what()).dump() + "\n\n";
    }
    lock.lock();
    recent_.emplace_back(++event_seq_, std::move(text));
    while (recent_.size() > kRecentEvents) recent_.pop_front();
    cv_.notify_all();
  }
}

}  // namespace derivlab::dashboard
