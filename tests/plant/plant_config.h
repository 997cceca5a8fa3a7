#pragma once
// A plant config from text, as derivlab-plant reads its file.
#include <string>

#include "derivlab/config/textproto.h"
#include "plant.pb.h"

namespace derivlab::plant::testing {

inline config::PlantConfig ParsePlantConfig(const std::string& text,
                                            const std::string& name = "plant.textproto") {
  config::PlantConfig c;
  config::ParseTextProto(text, name, c);
  return c;
}

}  // namespace derivlab::plant::testing
