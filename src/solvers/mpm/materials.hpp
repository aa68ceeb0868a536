#pragma once
// The MPM material registry: every material this build has, in dispatch order. Adding a
// material = its file in kernels/mpm/materials/ (see material.hpp) + its include and one entry
// in the list below; its scene keys, parsing, time step and kernels follow from the file.
#include "kernels/mpm/materials/drucker_prager.hpp"
#include "kernels/mpm/materials/fixed_corotated.hpp"
#include "kernels/mpm/materials/fluid.hpp"
#include "kernels/mpm/materials/material.hpp"
#include "kernels/mpm/materials/snow.hpp"
#include "kernels/mpm/materials/von_mises.hpp"

namespace splatsim {

using MpmMaterials = mpm::MaterialList<mpm::FixedCorotated, mpm::VonMises, mpm::Snow, mpm::Fluid, mpm::DruckerPrager>;

}  // namespace splatsim
