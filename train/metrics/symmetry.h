#pragma once
// Symmetry transformations of a model (BOP's models_info.json symmetries), as the symmetry-aware
// pose errors (MSSD, MSPD) use them. All transforms act in the object frame, lengths in mm.
#include <vector>

#include "render/geometry/pose.h"
#include "render/models/object_db.h"

namespace rdpn::metrics {

/// BOP's symmetry transformations of a model (bop_toolkit misc.get_symmetry_transformations):
/// the identity and the discrete symmetries (as read: R, translation in mm), each
/// combined with the continuous ones discretised into ceil(pi / max_step_rad) equal steps per
/// full turn about their axis through their offset point (bop: max_sym_disc_step = 0.01, so 315
/// steps). A step of 2 pi / ceil(pi / max_step_rad) <= 2 max_step_rad radians moves a point at
/// distance r from the axis by at most 2 max_step_rad r, i.e. max_step_rad x diameter for the
/// farthest vertex (bop's contract). Unlike bop_toolkit's loop from i = 1, the identity of the
/// continuous part is kept, so the result always starts with the identity and has
/// (1 + discrete) x (1 + continuous x (steps - 1)) entries: (1 + discrete) x steps for one
/// continuous symmetry. Element order: for each discrete D (identity first), for each continuous
/// C (identity first): C * D (X' = R_C (R_D X + t_D) + t_C), as bop_toolkit combines them.
/// Each is a Pose (R, t_mm) in the object frame: X' = R X + t.
/// The symmetries were validated when models_info.json was read (render/models/model_symmetries.h);
/// max_step_rad must be in [1e-5, pi] (RDPN_CHECK).
std::vector<Pose> symmetry_transforms(const ModelInfo& info, double max_step_rad = 0.01);

/// True when the model has any discrete or continuous symmetry.
bool is_symmetric(const ModelInfo& info);

}  // namespace rdpn::metrics
