// libFuzzer harness: the MCAP reader on an arbitrary image, in memory (ReadBytes) and as a file
// (ReadRecordedMeasurements, the path of `derivlab estimate --input RUN.mcap`, which maps it),
// with every derivlab/measurement sample decoded. Damage must end up in Recording::problems or
// a std::runtime_error naming the file, never in a crash.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "derivlab/mcap/measurements.h"
#include "derivlab/mcap/reader.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace derivlab;
  const mcap::Recording r = mcap::ReadBytes(data, size, "fuzz.mcap");
  for (const mcap::Message& m : r.messages) {
    // A damaged file may hold a message of a channel it never defines (ChannelOf: nullptr).
    const mcap::Channel* channel = r.ChannelOf(m);
    if (channel == nullptr || channel->topic != mcap::kMeasurementTopic) continue;
    try {
      const mcap::RecordedMeasurement s = mcap::DecodeMeasurement(m.data.data(), m.data.size());
      if (s.channels.size() > static_cast<std::size_t>(mcap::kMaxMeasurementChannels))
        fuzz::Fail("a measurement with more channels than the type holds");
    } catch (const std::runtime_error&) {
    }
  }
  const auto path = fuzz::WriteScratch("recording.mcap", data, size);
  try {
    const mcap::RecordedSignal s = mcap::ReadRecordedMeasurements(path, "", "");
    if (s.t_s.size() != s.value.size() || s.t_s.size() != s.sample.size())
      fuzz::Fail("recorded signal columns of different lengths");
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(path.string()) == std::string::npos)
      fuzz::Fail(std::string("error does not name the file: ") + e.what());
  }
  return 0;
}
