#pragma once
// The constraint types of the XPBD solver: one device header each in kernels/xpbd/ (its C(x) and
// gradient), one line in this list. The driver keeps a ConstraintSet per type, colours it at
// setup and projects it with the generic XPBD update (kernels/xpbd/project.hpp).
#include <type_traits>

#include "kernels/xpbd/attachment.hpp"
#include "kernels/xpbd/dihedral_bending.hpp"
#include "kernels/xpbd/isometric_bending.hpp"
#include "kernels/xpbd/distance.hpp"
#include "kernels/xpbd/neo_hookean.hpp"
#include "kernels/xpbd/tet_volume.hpp"

namespace splatsim {

template <class... Cs>
struct XpbdConstraintList {
  static constexpr int count = sizeof...(Cs);
};

using XpbdConstraints = XpbdConstraintList<
    xpbd::Distance,         // stretch: triangle edges of cloth
    xpbd::DihedralBending,  // bending: two triangles sharing an edge
    xpbd::IsometricBending, // bending: Bergou et al.'s quadratic model on the same stencil (cloth bending = "isometric")
    xpbd::Attachment,       // compliant pins
    xpbd::TetVolume,        // soft bodies: volume of a tetrahedron
    xpbd::NeoHookean>;      // soft bodies: stable Neo-Hookean (deviatoric + hydrostatic rows)

template <class... Cs, class Fn>
void for_each_constraint_type(XpbdConstraintList<Cs...>, Fn&& f) {
  (f(Cs{}), ...);
}

// Position of C in the list.
template <class C, class... Cs>
constexpr int constraint_index(XpbdConstraintList<Cs...>) {
  int i = 0, found = -1;
  ((std::is_same<C, Cs>::value ? (found = i, ++i) : ++i), ...);
  return found;
}

}  // namespace splatsim
