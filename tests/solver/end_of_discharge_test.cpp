// The end-of-discharge stop (stop.* keys; docs/case-file.md, "End of the run") on the scaled-down case: a run whose
// discharge has ended stops early and says so, with the mass loss of the same run taken to time.flow_time_s; a run
// that still flows at time.flow_time_s does not stop early.
#include <catch2/catch.hpp>

#include "solver/case/case_file.hpp"
#include "solver/run/drawdown_run.hpp"
#include "tests/solver/small_case.hpp"

using namespace dd;

using test::small_case;

namespace {

RunResult run(const CaseConfig& c) { return test::run_quiet(c); }

}  // namespace

TEST_CASE("end of discharge: an arched run stops early with the mass loss of the full-length run", "[stop]") {
  // Arches at once (docs/solver.md): the upper box loses a few particles, then nothing moves.
  const std::vector<std::string> arch = {"apparatus.slot_width_m=0.03", "contact.ced_j_m3=7e5", "time.flow_time_s=1.6"};
  const RunResult stopped = run(small_case(arch));
  auto full_overrides = arch;
  full_overrides.push_back("stop.when_discharged=false");
  full_overrides.push_back("stop.snapshot_when_discharged=true");
  const RunResult full = run(small_case(full_overrides));
  CHECK(stopped.stop_reason == "discharge_ended");
  CHECK(full.stop_reason == "flow_time");
  REQUIRE(stopped.arching);
  const double flowed = stopped.end_time_s - stopped.flap_open_time_s;
  CHECK(flowed < 1.2);  // at least 0.4 s of the 1.6 s saved
  CHECK(flowed >= 0.3);  // not before the hold time
  CHECK(full.end_time_s - full.flap_open_time_s == Approx(1.6).margin(1e-3));
  // The same run up to the stop (deterministic), and nothing leaves the upper box afterwards: the losses agree to
  // within one particle (1.9e-4 kg at most here).
  CHECK(std::abs(stopped.mass_loss_kg - full.mass_loss_kg) <= 2e-4);
  // The full-length run marks where it would have stopped: its "discharge_ended" snapshot is the stopped run's
  // end state, bit for bit, so one run to time.flow_time_s measures both ends.
  CHECK(full.discharge_ended_time_s == stopped.discharge_ended_time_s);
  CHECK(stopped.discharge_ended_time_s == stopped.end_time_s);
  const Snapshot* mark = nullptr;
  for (const auto& s : full.snapshots)
    if (s.label == "discharge_ended") mark = &s;
  REQUIRE(mark != nullptr);
  const Snapshot& end = stopped.snapshots.back();
  CHECK(end.label == "end");
  CHECK(mark->time_s == end.time_s);
  CHECK(mark->id == end.id);
  CHECK(mark->x == end.x);
  CHECK(mark->v == end.v);
}

TEST_CASE("end of discharge: a run still flowing at time.flow_time_s is not stopped early", "[stop]") {
  // 0.5 s after the opening the 50 mm slot still discharges about 0.6 kg/s.
  const RunResult r = run(small_case({"time.flow_time_s=0.5"}));
  CHECK(r.stop_reason == "flow_time");
  CHECK(r.end_time_s - r.flap_open_time_s == Approx(0.5).margin(1e-3));
  CHECK_FALSE(r.arching);
}
