#pragma once
// Turning what a distributed scenario run heard into the in-process simulation's result shape.

#include <filesystem>

#include "derivlab/lab/scenario.h"
#include "scenario_listener.h"

namespace derivlab::lab {

/// Reads <dir>/monitor/report.json into out.monitored (sorted by id), or says in
/// out.monitor_note why there is none.
void ReadMonitorReport(const std::filesystem::path& dir, DistributedResult& out);

/// Fills out.result (traces, residuals, fault report, events, outcome and score) and out.steps
/// from what `heard` heard, out.services and out.failed_service.
void BuildResult(const DistributedSpec& spec, const pendulum::LabDesigns& designs, const ScenarioListener& heard,
                 DistributedResult& out);

}  // namespace derivlab::lab
