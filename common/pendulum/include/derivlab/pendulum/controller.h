#pragma once
/// @file
/// The pendulum lab's controller: side-step on the feedforward u*_side, wait for the fault
/// report (deadline t = 0: no report means hold the cart still), swing-up on the feedforward
/// u*_up, then stabilise upright with the LQR. After a report it compensates the isolated fault:
/// u → u/f̂_a, x_m → x_m − f̂_x, φ_m → φ_m − f̂_φ (Section V-B).
///
/// The LQR acts on the cart acceleration a = −K·[x_c − x_ref, ẋ̂, φ_c, φ̂']; the velocity command
/// is carried on continuously (u_{k+1} = u_k + u̇_k·Ts), and the command sent is
/// (u, u̇) = (u, a)/f̂_a.
///
/// Plan(): with each command the controller can tell what it will command over the next steps,
/// for a free-running plant to apply when the next commands are late (a stall of the controller
/// or of the estimators). The side-step, the swing-up and a hold are open loop: their plan is
/// exactly what Step() will return for those steps whatever the measurements (the fault report
/// decides at t = 0 between swing-up and hold; a plan made before the report says hold). The
/// stabilisation plans the LQR's prediction: the closed loop of the linearised upright model
/// (zero-order hold of the acceleration over each Ts, discretised exactly) from the last
/// error state, for at most ControllerConfig::feedback_plan_steps steps, since the model
/// ignores the estimates' delay and noise.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "derivlab/pendulum/diagnosis.h"
#include "derivlab/pendulum/lqr.h"
#include "derivlab/pendulum/model.h"
#include "derivlab/pendulum/trajectory.h"

namespace derivlab::pendulum {

/// The phases of the experiment.
enum class Phase { kSideStep, kSwingUp, kStabilise, kHold, kSafeStop };
/// "side-step", "swing-up", "stabilise", "hold", "safe-stop".
const char* ToString(Phase p);

/// Controller settings.
struct ControllerConfig {
  LqrWeights lqr;
  bool compensate = true;       ///< apply the fault report's compensation
  double ts_s = 1e-3;
  double safe_stop_decel_m_s2 = 5.0;  ///< deceleration of a safe stop / hold
  /// Steps of the stabilisation's predicted commands in a Plan() (≥ 0): how long the linear
  /// prediction may stand in for the feedback. 256 steps (0.256 s at Ts = 1 ms, the whole
  /// plan of a ControlCommand): under load, stalls of 280-320 ms right after the LQR took over
  /// outlasted a 100-step prediction and the 50 ms hold after it, and the cart hit the rail; the
  /// open-loop prediction of the upright loop drifts far less in that time than a held or zero
  /// input does.
  int feedback_plan_steps = 256;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// One control step's inputs (measurements and the estimates of the configured variant).
struct ControlInput {
  double t_s = 0.0;
  double x_m = 0.0;
  double phi_m = 0.0;
  double xdot_hat = 0.0;    ///< ẋ̂ from the velocity estimator variant
  double phidot_hat = 0.0;  ///< φ̂' from the velocity estimator variant
  bool estimates_ok = true; ///< false when the estimate source is not ready/lost
};

/// The sequencing state machine and the stabilising LQR.
class PendulumController {
 public:
  /// Throws std::invalid_argument for a bad config; std::runtime_error if the LQR cannot be
  /// designed.
  PendulumController(const PendulumParams& params, const Trajectory& side_step,
                     const Trajectory& swing_up, const ControllerConfig& config);

  /// Delivers the diagnosis' report. Accepted before t = 0 only (later ones are logged and
  /// ignored); an invalid report counts as none arriving.
  void OnFaultReport(const FaultReport& report, double now_s);
  /// The command for the interval [t, t + Ts].
  Command Step(const ControlInput& in);
  /// The commands planned for the steps from the last Step() on: out[0] is the command that
  /// Step() returned (for t), out[i] the one for t + i·Ts. Fills a prefix of `out` and returns
  /// its length: out.size() in the open-loop phases and a hold or safe stop, fewer when the
  /// stabilisation's prediction reaches feedback_plan_steps, 0 before the first Step().
  /// Does not change what the next Step() returns. Keeps the feed-forward entries it computed,
  /// so that in the open-loop phases a step's plan costs one new entry (the next step's plan
  /// is this one shifted by a step).
  std::size_t Plan(std::span<Command> out);
  /// Stops the experiment safely (decelerate the cart, no more swing-up) and records why.
  void SafeStop(const std::string& why, double now_s);

  Phase phase() const noexcept { return phase_; }
  bool report_received() const noexcept { return have_report_; }
  const FaultReport& report() const noexcept { return report_; }
  /// Timestamped events ("t=-0.220 fault report: actuator ...", "t=0.000 swing-up").
  const std::vector<std::string>& events() const noexcept { return events_; }
  /// The reason of a hold or safe stop ("" otherwise).
  const std::string& stop_reason() const noexcept { return stop_reason_; }
  const Eigen::RowVector4d& gain() const noexcept { return k_; }
  /// The cart position the stabiliser holds (m, measured frame after compensation).
  double x_ref_m() const noexcept { return x_ref_m_; }

 private:
  void Log(double t, const std::string& what);
  // One step's command of each kind; each carries the velocity command u_next on.
  Command Decelerate(double& u_next) const;
  Command Feedforward(const Trajectory& tr, double t_s, double& u_next) const;
  Command Lqr(const Eigen::Vector4d& e, double& u_next) const;
  Command Compute(const ControlInput& in);
  PendulumParams params_;
  Trajectory side_, up_;
  ControllerConfig config_;
  Eigen::RowVector4d k_;
  Phase phase_ = Phase::kSideStep;
  bool have_report_ = false;
  FaultReport report_;
  double fa_ = 1.0, fx_ = 0.0, fphi_ = 0.0;
  double x_shift_m_ = 0.0;   // swing-up started here relative to its design
  double x_ref_m_ = 0.0;
  double u_next_ = 0.0;      // velocity command carried on (plant units)
  Eigen::Matrix4d phi_cl_;   // one step Ts of the LQR's closed loop, s_{k+1} = phi_cl_·s_k
  bool stepped_ = false;     // the last Step(): its time, command and (stabilise) error state
  double last_t_s_ = 0.0;
  Command last_;
  Eigen::Vector4d last_e_ = Eigen::Vector4d::Zero();
  // Plan(): feed-forward entries by step index n = round(t/Ts), a ring indexed n mod size;
  // valid for the compensation gain and report state they were computed with.
  struct PlannedEntry {
    long long step = 0;
    bool valid = false;
    Command c;
  };
  std::vector<PlannedEntry> planned_;
  double planned_fa_ = 1.0;
  bool planned_report_ = false;
  std::vector<std::string> events_;
  std::string stop_reason_;
};

}  // namespace derivlab::pendulum
