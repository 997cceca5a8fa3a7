#pragma once
/// @file
/// The live dashboard's HTTP server (cpp-httplib, its own threads):
///   GET  /                the page and its files, from `www_dir`
///   GET  /api/state       the whole state as JSON (state())
///   GET  /api/events      Server-Sent Events: one `data: {json}` event (next_event()) every
///                         1 / event_rate_hz seconds while a page listens (none is made, and
///                         next_event is not called, while none does)
///   POST /api/variants    a variant change (ParseVariantRequest), with the control token in the
///                         X-Derivlab-Token header: 403 without it, 400 naming the field for a
///                         bad body, 409 with the estimator's reason when it refuses, 504 when
///                         the effect was not seen in time, 200 when it was; the answer is
///                         {"ok": bool, "message": "..."} and a refused request changes nothing.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "derivlab/lab/variant_control.h"

namespace httplib {
class Server;
}

namespace derivlab::dashboard {

struct ServerOptions {
  std::string address = "127.0.0.1";
  int port = 0;                   ///< 1..65535; 0 = any free port (see Server::port())
  std::string token;              ///< "" = a random one (RandomToken())
  std::filesystem::path www_dir;  ///< the page's files (index.html, app.js, uPlot)
  double event_rate_hz = 12.5;    ///< the page redraws at 10 Hz
};

/// The callbacks. state and next_event are called from the server's threads: they must lock
/// what they read. control blocks until the request's outcome is known.
struct ServerHooks {
  std::function<nlohmann::json()> state;
  std::function<nlohmann::json()> next_event;
  std::function<lab::VariantReply(const lab::VariantRequest&)> control;
};

/// 32 hexadecimal digits from std::random_device.
std::string RandomToken();

class Server {
 public:
  /// Binds and starts serving. Throws std::runtime_error naming the address and port when it
  /// cannot bind, std::invalid_argument when www_dir has no index.html.
  Server(ServerOptions options, ServerHooks hooks);
  /// Stops the event thread and the server (open event streams end).
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// http://ADDRESS:PORT/
  std::string url() const;
  const std::string& token() const noexcept { return options_.token; }
  /// The port it listens on.
  int port() const noexcept { return options_.port; }
  /// Events made so far.
  std::uint64_t events() const;
  /// Whether a page listens to /api/events now (what the events carry need not be made
  /// while none does).
  bool listening() const noexcept { return listeners_.load() > 0; }

 private:
  void EventLoop();

  ServerOptions options_;
  ServerHooks hooks_;
  std::unique_ptr<httplib::Server> http_;
  std::thread http_thread_;
  std::thread event_thread_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::uint64_t event_seq_ = 0;
  std::atomic<int> listeners_{0};  // open event streams
  std::deque<std::pair<std::uint64_t, std::string>> recent_;  // the last events, oldest first
  std::mutex control_mu_;  // one variant request at a time
};

}  // namespace derivlab::dashboard
