#pragma once
// Assets a scene refers to, loaded and checked before the Plan and the World: the splat file
// and which of its Gaussians each object takes. Bad or missing files are InputErrors (exit 2).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "assets/mesh.hpp"
#include "io/gaussian_cloud.hpp"
#include "scene/scene.hpp"
#include "splat/background_collider.hpp"
#include "splat/splat_transform.hpp"

namespace splatsim {

// What load_assets found wrong in the splat and how it was handled (also printed as warnings).
struct SplatHealth {
  std::size_t non_finite = 0;     // NaN/Inf in position, scale, rotation, opacity or colour: skipped
  std::size_t zero_rotation = 0;  // |q| = 0: replaced by the identity
  std::size_t absurd_scale = 0;   // sigma above the domain diagonal or below 1e-9 m: clamped
};

struct Assets {
  std::shared_ptr<const GaussianCloud> splat;                 // null when the scene has none; in the simulation frame
  std::shared_ptr<const GaussianCloud> splat_as_read;         // the file's values untouched (the same cloud when nothing changed)
  SplatTransform splat_transform;                             // capture -> simulation frame ([splat] scale, rotation, translation)
  std::shared_ptr<const BackgroundSdf> background;            // [splat.collider]; null without one
  std::vector<std::vector<std::uint32_t>> object_gaussians;   // per scene object: splat indices it took
  std::vector<std::uint8_t> moving;                           // per splat Gaussian: 1 if an object took it
  std::vector<std::uint8_t> skipped;                          // per splat Gaussian: 1 if unusable (non-finite)
  SplatHealth health;
  std::vector<std::string> warnings;                          // for the user (stderr)
  std::vector<std::shared_ptr<const LoadedMesh>> object_meshes;    // per object: placed mesh (shape = mesh)
  std::vector<std::shared_ptr<const LoadedMesh>> collider_meshes;  // per collider: placed mesh (shape = mesh)
  std::size_t static_count() const;                           // usable Gaussians no object took
};

Assets load_assets(const Scene& scene);

// A mesh file scaled, rotated (extrinsic x-y-z degrees) and moved so its bounding-box centre is at `shape.center`.
std::shared_ptr<const LoadedMesh> load_placed_mesh(const Shape& shape, const SourceLoc& loc, const std::string& key);

}  // namespace splatsim
