#include "derivlab/process/spec.h"

#include <cstring>
#include <utility>

namespace derivlab::process {

std::string ProcessResult::Describe() const {
  std::string s = name + " (pid " + std::to_string(pid) + "): ";
  if (killed_after_grace) return s + "did not stop within the grace period; killed";
  if (status_lost)
    return s + "ended, but its exit status is lost (reaped elsewhere: is SIGCHLD ignored?)";
  if (term_signal != 0) return s + "killed by signal " + std::to_string(term_signal) + " (" + strsignal(term_signal) + ")";
  return s + "exited with code " + std::to_string(exit_code);
}

ExecArgs::ExecArgs(const ProcessSpec& spec, std::vector<std::string> env)
    : exe_(spec.executable), args_(spec.args), env_(std::move(env)) {
  argv_.push_back(exe_.data());
  for (auto& a : args_) argv_.push_back(a.data());
  argv_.push_back(nullptr);
  for (auto& e : env_) envp_.push_back(e.data());
  envp_.push_back(nullptr);
}

}  // namespace derivlab::process
