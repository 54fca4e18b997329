#pragma once
/// The particle-particle contact law of contact_law.hpp for a batch of contacts in structure-of-arrays form,
/// written so that the compiler vectorises it across contacts (SSE2 everywhere; AVX2 or AVX-512 where the CPU has
/// it, chosen at run time). Every lane runs contact_kernel (contact_law.hpp), the scalar law's own source, and the
/// file is compiled without FMA contraction, so the results are bit-identical to the scalar law. Covered: rolling
/// none or EPSD2 with the rotation or projected-torque memory, the cohesion models with kBatch, no bridges; particle
/// pairs and particle-wall contacts; compute_forces uses the scalar law for everything else.
#include <cstddef>
#include <optional>

#include "solver/case/case_config.hpp"
#include "solver/contact/effective_properties.hpp"

namespace dd::contact {

constexpr std::size_t kBatch = 32;  ///< contacts per batch

/// Inputs and outputs of one batch, one array entry per contact (lane).
struct alignas(64) ContactBatch {
  // in: centre difference x_i - x_j and its squared norm, radii, masses, relative velocity, angular velocities
  alignas(64) double dx[kBatch], dy[kBatch], dz[kBatch], dist2[kBatch];
  alignas(64) double ri[kBatch], rj[kBatch], mi[kBatch], mj[kBatch];
  alignas(64) double vx[kBatch], vy[kBatch], vz[kBatch];
  alignas(64) double wix[kBatch], wiy[kBatch], wiz[kBatch], wjx[kBatch], wjy[kBatch], wjz[kBatch];
  // in/out: the history (shear displacement, rolling rotation)
  alignas(64) double sx[kBatch], sy[kBatch], sz[kBatch], rx[kBatch], ry[kBatch], rz[kBatch];
  // out: force on i, torques on i and j, overlap / smaller radius
  alignas(64) double fx[kBatch], fy[kBatch], fz[kBatch];
  alignas(64) double tix[kBatch], tiy[kBatch], tiz[kBatch], tjx[kBatch], tjy[kBatch], tjz[kBatch];
  alignas(64) double ov[kBatch];
  // in, wall batches only: the wall material's constants (PairConstants fields) per lane
  alignas(64) double e_star[kBatch], g_star[kBatch], beta[kBatch], mu[kBatch], mu_r[kBatch], ced[kBatch],
      w_coh[kBatch];
};

/// Whether the batch kernel covers this rolling model and memory (else the scalar law is used); the cohesion model
/// must have a batch form too (cohesion_model.hpp kBatch).
inline bool batch_supported(RollingModel r, const PairConstants& pc, bool capillary) {
  return !capillary && (r == RollingModel::kNone ||
                        (r == RollingModel::kEpsd2 && pc.rolling_history != RollingHistory::kTorqueLiggghts));
}

/// The instruction sets the batch kernel is compiled for. Every one gives bit-identical results: the kernel's file
/// is compiled with -ffp-contract=off, so AVX-512 (which has FMA) does not fuse a multiply and an add either.
enum class BatchIsa { kSse2 = 0, kAvx2 = 1, kAvx512 = 2 };
const char* to_string(BatchIsa isa);
bool batch_isa_supported(BatchIsa isa);  ///< whether this CPU runs it
/// The one evaluate_contact_batch uses: the widest this CPU supports, unless force_batch_isa chose one.
BatchIsa batch_isa();
/// For benchmarks and tests (an A/B of the instruction sets on identical work): every later call uses `isa`;
/// std::nullopt restores the automatic choice. Throws std::invalid_argument when the CPU does not support `isa`.
void force_batch_isa(std::optional<BatchIsa> isa);

/// Evaluates lanes [0, count) of `b`: particle pairs with the constants `pc`, or (`wall`) particle-wall contacts
/// (dx, dist2: x_i minus the closest wall point; ri, mi, v, w_i of the particle; constants per lane; pc unused).
void evaluate_contact_batch(RollingModel r, CohesionModel c, const PairConstants& pc, ContactBatch& b,
                            std::size_t count, double dt, bool cohesion_reduces_limits, bool wall = false);

}  // namespace dd::contact
