// Checkpoints (solver/run/drawdown_run.cpp, Simulation::load_state): the input is a checkpoint's payload. The
// target writes the header (magic, size, checksum) itself, so the fuzzer explores the payload parser rather than
// the checksum; with an odd first byte it also prefixes the payload with the case and thread count the run
// expects, so the parser gets past them to the particle state. A payload that loads is run for one check
// interval and stopped (a stop request: checkpoint written, Interrupted thrown).
#include <atomic>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/binary_stream.hpp"
#include "solver/io/safe_file.hpp"
#include "solver/run/drawdown_run.hpp"
#include "tests/fuzz/fuzz_common.hpp"

namespace {

const dd::CaseConfig& fuzz_case() {
  static const dd::CaseConfig c =
      dd::load_case(DD_SMALL_CASE, {"fill.particle_count=20", "guards.check_interval_steps=5",
                                    "fill.settle_min_time_s=0", "fill.settle_max_time_s=0.001",
                                    "time.flow_time_s=0.001"});
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const dd::CaseConfig& c = fuzz_case();
  const std::string out = (dd::fuzz::scratch_dir() / "run.h5").string();
  std::ostringstream payload(std::ios::binary);
  if (size > 0 && (data[0] & 1)) {
    dd::io::BinaryWriter w(payload);
    w.str(c.resolved_toml);
    w.put(std::int32_t{1});
    ++data;
    --size;
  }
  payload.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  const std::string body = payload.str();
  std::ostringstream file(std::ios::binary);
  dd::io::BinaryWriter fw(file);
  file.write("DDCKPT03", 8);
  fw.put(static_cast<std::uint64_t>(body.size()));
  fw.put(dd::io::fnv1a64(body));
  file << body;
  dd::io::write_file_atomic(out + ".ckpt", file.str());
  std::atomic<bool> stop{true};
  dd::RunOptions o;
  o.threads = 1;
  o.out_path = out;
  o.resume = true;
  o.stop_requested = &stop;
  try {
    (void)dd::run_drawdown(c, o);
  } catch (const dd::IoError&) {
  } catch (const dd::ConfigError&) {
  } catch (const dd::PhysicsError&) {
  } catch (const dd::Interrupted&) {
  }
  std::error_code ec;
  std::filesystem::remove(out, ec);
  return 0;
}
