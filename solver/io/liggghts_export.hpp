#pragma once
/// Export of a draw-down case as an equivalent LIGGGHTS 3.8 input deck (docs/liggghts.md): in.drawdown, one
/// ASCII STL per wall group, the initial particles as a data file, the case as run, and liggghts_export.txt
/// (what dem-import-liggghts needs to turn the LIGGGHTS output back into our run file).
#include <cstdint>
#include <string>
#include <vector>

#include "solver/case/case_config.hpp"
#include "solver/geometry/wall.hpp"
#include "solver/sim/particles.hpp"

namespace dd::io {

/// Atom types of the deck: 1 particles, then one per wall group.
enum LiggghtsType : int { kTypeParticle = 1, kTypeUpperBox = 2, kTypeFlaps = 3, kTypeLowerBox = 4 };

enum class LiggghtsInsertion {
  kLattice,  ///< read_data of exactly the particles our insertion places (same start; the default)
  kPack,     ///< fix insert/pack with particletemplate/sphere + particledistribution/discrete (own random stream)
};

struct LiggghtsExportOptions {
  double open_time_s = -1.0;  ///< flaps removed at this simulated time; < 0: fill.settle_max_time_s
  LiggghtsInsertion insertion = LiggghtsInsertion::kLattice;
  int radius_classes = 5;                  ///< discrete classes approximating a uniform radius distribution
  std::int64_t mass_interval_steps = 0;    ///< fix print interval; 0: from output.loadcell_interval_s
  std::int64_t thermo_interval_steps = 1000;
};

/// One discrete size class of the deck: radius and LIGGGHTS mass fraction (particledistribution/discrete
/// takes mass fractions, our case number fractions).
struct LiggghtsSizeClass {
  double radius_m = 0.0;
  double number_fraction = 0.0;
  double mass_fraction = 0.0;
};

/// The size classes: a discrete case as it is; a uniform one as `classes` equal-width bins in radius, each
/// represented by its midpoint with number fraction 1/classes.
std::vector<LiggghtsSizeClass> liggghts_size_classes(const ParticleSpec& p, int classes);

/// Everything the deck is made of, computed once from the case.
struct LiggghtsDeckInput {
  Particles particles;           ///< initial particles (lattice insertion)
  std::vector<RectWall> walls;   ///< the apparatus walls as our solver builds them
  DomainBox domain;
  double dt_s = 0.0;
  std::int64_t open_step = 0;    ///< step at which the flaps are removed
  std::int64_t flow_steps = 0;
  std::vector<std::int64_t> snapshot_steps;  ///< after opening, absolute steps
  std::vector<std::string> snapshot_labels;  ///< labels as our run file uses them
  double skin_m = 0.0;
};

LiggghtsDeckInput liggghts_deck_input(const CaseConfig& c, const LiggghtsExportOptions& o);

/// The text of in.drawdown.
std::string liggghts_deck(const CaseConfig& c, const LiggghtsExportOptions& o, const LiggghtsDeckInput& in);

/// ASCII STL of a set of rectangles (two triangles each).
std::string stl_of_rects(const std::string& solid_name, const std::vector<const RectWall*>& rects);

struct LiggghtsExportResult {
  std::vector<std::string> files;  ///< written, relative to the directory
  std::int64_t particle_count = 0;
  double dt_s = 0.0;
  std::int64_t total_steps = 0;
};

/// Writes the deck and its files into `dir` (created if missing). Throws IoError.
LiggghtsExportResult export_liggghts(const CaseConfig& c, const std::string& dir, const LiggghtsExportOptions& o);

}  // namespace dd::io
