#pragma once
// Real processes for the monitor's multi-process tests: spawn the lab's services on their own
// DDS domain with the loopback profile (inherited from ctest's environment), log each to a file,
// signal them, wait for them with timeouts, and kill whatever is left when the test ends.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace derivlab::monitor::testing {

/// A lab of processes in a fresh folder, on one DDS domain.
class Lab {
 public:
  Lab(const std::string& name, int domain) : domain_(domain) {
    dir_ = std::filesystem::temp_directory_path() /
           ("derivlab-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "out");
  }
  ~Lab() {
    for (auto& [name, pid] : pids_) {
      if (pid > 0) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, 0);
      }
    }
  }
  Lab(const Lab&) = delete;
  Lab& operator=(const Lab&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path out() const { return dir_ / "out"; }

  /// Writes `text` to dir()/file and returns its path.
  std::string Write(const std::string& file, const std::string& text) const {
    std::ofstream(dir_ / file) << text;
    return (dir_ / file).string();
  }

  /// Starts build/bin/`exe` with `args` as process `name` (log in dir()/name.log).
  void Start(const std::string& name, const std::string& exe, const std::vector<std::string>& args) {
    const std::string path = std::string(DERIVLAB_BIN_DIR) + "/" + exe;
    const std::string log = (dir_ / (name + ".log")).string();
    const pid_t pid = ::fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::setenv("DERIVLAB_DOMAIN", std::to_string(domain_).c_str(), 1);
      ::setenv("DERIVLAB_OUT", out().c_str(), 1);
      if (std::getenv("CYCLONEDDS_URI") == nullptr) {
        ::setenv("CYCLONEDDS_URI",
                 ("file://" + std::string(DERIVLAB_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml").c_str(), 1);
      }
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(path.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(path.c_str(), argv.data());
      std::perror(("exec " + path).c_str());
      ::_exit(127);
    }
    pids_[name] = pid;
  }

  void Signal(const std::string& name, int sig) {
    if (pids_.count(name) && pids_[name] > 0) ::kill(pids_[name], sig);
  }

  /// Waits up to `timeout_s` for `name` to exit; returns its exit code (128+signal when
  /// killed; the same code again once it has exited), or -1 on timeout.
  int Wait(const std::string& name, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    pid_t& pid = pids_[name];
    if (pid == 0 && exit_codes_.count(name) != 0) return exit_codes_[name];
    while (pid > 0) {
      int status = 0;
      const pid_t r = ::waitpid(pid, &status, WNOHANG);
      if (r == pid) {
        pid = 0;
        return exit_codes_[name] = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() > end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }

  /// SIGTERM, then waits up to `timeout_s`; returns the exit code (-1 on timeout).
  int Stop(const std::string& name, double timeout_s = 30) {
    Signal(name, SIGTERM);
    return Wait(name, timeout_s);
  }

  /// Runs build/bin/`exe` to the end (as `name`) and returns its exit code.
  int RunToEnd(const std::string& name, const std::string& exe,
               const std::vector<std::string>& args, double timeout_s = 60) {
    Start(name, exe, args);
    return Wait(name, timeout_s);
  }

  /// The log of process `name`.
  std::string Log(const std::string& name) const {
    std::ifstream f(dir_ / (name + ".log"));
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }

  /// Every process log, for a failure message.
  std::string Logs() const {
    std::ostringstream o;
    for (const auto& [name, pid] : pids_) {
      std::ifstream f(dir_ / (name + ".log"));
      std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      if (text.size() > 6000) text = "...\n" + text.substr(text.size() - 6000);
      o << "----- " << name << " -----\n" << text << "\n";
    }
    return o.str();
  }

  nlohmann::json Report() const {
    std::ifstream f(out() / "report.json");
    if (!f) return nlohmann::json();
    return nlohmann::json::parse(f);
  }

  static void Sleep(double s) {
    std::this_thread::sleep_for(std::chrono::duration<double>(s));
  }

 private:
  int domain_;
  std::filesystem::path dir_;
  std::map<std::string, pid_t> pids_;
  std::map<std::string, int> exit_codes_;  // of the processes that have exited
};

/// The variant entry `id` of a report (null when absent).
inline nlohmann::json Variant(const nlohmann::json& report, const std::string& id) {
  if (!report.contains("variants")) return nlohmann::json();
  for (const auto& v : report["variants"]) {
    if (v.value("id", "") == id) return v;
  }
  return nlohmann::json();
}

/// The health entry of service `name` in a report (null when absent).
inline nlohmann::json Service(const nlohmann::json& report, const std::string& name) {
  if (!report.contains("services")) return nlohmann::json();
  for (const auto& s : report["services"]) {
    if (s.value("service", "") == name) return s;
  }
  return nlohmann::json();
}

}  // namespace derivlab::monitor::testing
