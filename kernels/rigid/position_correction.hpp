#pragma once
// How a contact solve removes penetration (SPEC §5.1): not at all, by raising the normal
// velocity target (Baumgarte), or by a separate pseudo-velocity solve used for positions only
// (split impulse, which adds no kinetic energy).
namespace splatsim::rigid {

enum class PositionCorrection : int { None = 0, Baumgarte = 1, SplitImpulse = 2 };

}  // namespace splatsim::rigid
