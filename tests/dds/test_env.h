#pragma once
// What every in-process DDS test of derivlab::dds needs: its own domain on the loopback profile
// and a measurement sample to send.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "derivlab/dds/entity.h"
#include "derivlab/msg/topics.h"

namespace derivlab::dds::testing {

// Domains 10-39 belong to the lab backbone's tests; these in-process ones use 30-36 and 175-179,
// one per test so tests can run in parallel.
inline void UseDomain(int d) {
  setenv("DERIVLAB_DOMAIN", std::to_string(d).c_str(), 1);
  // Hard rule: loopback only. ctest sets the profile; a hand-run test binary gets it here.
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0')
    setenv("CYCLONEDDS_URI", "file://" DERIVLAB_SOURCE_DIR "/deploy/cyclonedds/loopback.xml", 1);
}

inline derivlab_msg_Measurement MakeMeasurement(std::uint64_t seq) {
  derivlab_msg_Measurement m{};
  msg::SetName(m.source, "test-plant");
  m.seq = seq;
  m.ts_s = 0.001;
  m.t_s = static_cast<double>(seq) * m.ts_s;
  m.pub_time_ns = WallTimeNs();
  m.count = 2;
  msg::SetName(m.channels[0].name, "x1");
  m.channels[0].value = std::sin(m.t_s);
  msg::SetName(m.channels[1].name, "x2");
  m.channels[1].value = std::cos(m.t_s);
  return m;
}

}  // namespace derivlab::dds::testing
