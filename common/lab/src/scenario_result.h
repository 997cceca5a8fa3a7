#pragma once
// Turning what a distributed scenario run heard into the in-process simulation's result shape.

#include "derivlab/lab/scenario.h"
#include "scenario_listener.h"

namespace derivlab::lab {

/// Fills out.monitored (sorted by id) from the monitor's newest summary of each variant that
/// `heard` heard; says in out.monitor_note why there is none, or that the monitor's final
/// summaries did not arrive. Call after out.services is filled.
void FillMonitored(const ScenarioListener& heard, DistributedResult& out);

/// Fills out.result (traces, residuals, fault report, events, outcome and score) and out.steps
/// from what `heard` heard, out.services and out.failed_service.
void BuildResult(const DistributedSpec& spec, const pendulum::LabDesigns& designs, const ScenarioListener& heard,
                 DistributedResult& out);

}  // namespace derivlab::lab
