#pragma once
/// @file
/// The interface every simulated plant model implements (no DDS here): the plant service
/// advances it to each sample time and publishes its channels. Each model is a class in its
/// own file (chen_plant.h, ...), created by MakePlantModel() in plant_models.cpp from the
/// `model` oneof of the plant config.

#include <array>
#include <cstdint>
#include <optional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

namespace derivlab::config {
class PlantConfig;
}

namespace derivlab::plant {

/// Highest truth derivative a channel carries (matches the IDL's MAX_TRUTH_DERIV).
inline constexpr int kMaxTruthDeriv = 3;

/// True value and derivatives of one channel at the current time.
struct TruthValue {
  int count = 1;                                  ///< valid entries of d
  std::array<double, kMaxTruthDeriv + 1> d{};     ///< d[k] = k-th time derivative
};

/// A simulated plant. Not thread-safe.
class PlantModel {
 public:
  virtual ~PlantModel() = default;
  /// "chen", "pendulum", ...
  virtual std::string_view kind() const = 0;
  /// Names of the measured channels, fixed for the model's lifetime (at most 8).
  virtual std::span<const std::string> channels() const = 0;
  /// Integrates the model to time `t_s` (>= the current time).
  virtual void AdvanceTo(double t_s) = 0;
  /// The noiseless value and derivatives of every channel at the current time; `out` has
  /// channels().size() entries.
  virtual void Truth(std::span<TruthValue> out) const = 0;
  /// Applies a control input (u and its time derivative) from now on; models without input
  /// ignore it.
  virtual void SetInput(double /*u*/, double /*u_dot*/) {}
  /// True when SetInput means something (the plant node then reads ControlCommands).
  virtual bool takes_input() const { return false; }
  /// Reads the model's own sensors at the current time into `out` (channels().size() entries)
  /// and returns true; the default returns false: the model has no sensors of its own and the
  /// node applies its generic SensorModel (noise.sigma / noise.quantum) to Truth().
  virtual bool Measure(std::span<double> /*out*/) { return false; }
  /// Empty while the experiment may go on; otherwise why it ended (e.g. the pendulum's cart hit
  /// the rail), in words for the log. Once set it stays set and AdvanceTo() no longer moves.
  virtual std::string failure() const { return {}; }
  /// The time of sample k, seconds: k * ts_s for a simulated model; a recorded log's own
  /// timestamp of its k-th usable row, std::nullopt past its end.
  virtual std::optional<double> SampleTime(std::uint64_t k, double ts_s) const {
    return static_cast<double>(k) * ts_s;
  }
};

/// Creates the model the config's `model` oneof selects; `file` names the config in errors.
/// Throws config::ConfigError for a missing or invalid model.
std::unique_ptr<PlantModel> MakePlantModel(const config::PlantConfig& cfg,
                                           const std::string& file);

}  // namespace derivlab::plant
