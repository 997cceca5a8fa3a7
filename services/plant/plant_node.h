#pragma once
/// @file
/// derivlab-plant's node: steps a PlantModel at period Ts and publishes measurements (with
/// sensor noise) and ground truth on DDS.

#include <memory>
#include <string>

#include "derivlab/service/service.h"
#include "pacer.h"
#include "plant.pb.h"
#include "plant_model.h"
#include "sensor.h"

namespace derivlab::plant {

/// The validated plant configuration.
struct PlantSettings {
  std::string name = "plant";
  double ts_s = 1e-3;
  double duration_s = 0.0;  ///< simulated seconds; 0 = until stopped
  config::Pacing pacing = config::REALTIME;
  unsigned wait_for_subscribers = 0;
  unsigned wait_for_truth_subscribers = 0;
  double start_timeout_s = 30.0;
  double sigma = 0.0;
  double quantum = 0.0;
  std::uint64_t seed = 0;
  double health_period_s = 1.0;
};

/// Loads and validates `file`; throws config::ConfigError naming the file, field and value.
/// `model` receives the model the config selects.
PlantSettings LoadPlantSettings(const std::string& file, std::unique_ptr<PlantModel>* model);

class PlantNode {
 public:
  /// Creates the writers. Throws dds::DdsError.
  PlantNode(service::Service& svc, const PlantSettings& settings,
            std::unique_ptr<PlantModel> model);
  /// Runs until the simulated duration ends or a stop is requested; returns the exit code.
  int Run();

 private:
  bool WaitForSubscribers();
  void Publish(std::uint64_t k, double t_s);

  service::Service& svc_;
  PlantSettings settings_;
  std::unique_ptr<PlantModel> model_;
  SensorModel sensor_;
  dds::Writer<derivlab_msg_Measurement> measurements_;
  dds::Writer<derivlab_msg_GroundTruth> truth_;
};

}  // namespace derivlab::plant
