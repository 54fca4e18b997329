/// settled_energy: the draw-down case of a case file with the flaps kept closed; prints the rotational and
/// translational kinetic energy over time (docs/liggghts.md, "Energy"). Same insertion, walls and models as
/// dem-run. Usage: settled_energy CASE TIME_S INTERVAL_S [key=value ...]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "solver/case/case_file.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: settled_energy CASE TIME_S INTERVAL_S [key=value ...]\n");
    return 2;
  }
  try {
    const std::vector<std::string> overrides(argv + 4, argv + argc);
    const dd::CaseConfig c = dd::load_case(argv[1], overrides);
    const double t_end = std::atof(argv[2]), every = std::atof(argv[3]);
    auto ins = dd::insert_upper_box(c, dd::particle_count_for_fill(c));
    const auto walls = dd::apparatus_walls(c, ins.top_z_m);
    const auto ts = dd::choose_time_step(c);
    dd::Simulation sim(dd::make_setup(c, walls, ts, 1), std::move(ins.particles));
    std::printf("# time_s ke_rotational_j ke_translational_j max_omega_rad_s  (rolling_history %s)\n",
                dd::to_string(c.contact.rolling_history));
    double next = every;
    while (sim.time_s() < t_end - 0.5 * ts.dt_s) {
      sim.step();
      if (sim.time_s() >= next - 0.5 * ts.dt_s) {
        double mw = 0;
        for (const auto& w : sim.particles().w) mw = std::max(mw, w.norm());
        std::printf("%.4f %.4e %.4e %.4g\n", sim.time_s(), sim.kinetic_energy_rotational(),
                    sim.kinetic_energy_translational(), mw);
        std::fflush(stdout);
        next += every;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "settled_energy: %s\n", e.what());
    return 2;
  }
  return 0;
}
