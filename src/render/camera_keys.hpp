#pragma once
// The optional [camera] table of a scene (docs/scene-format.md): the preview camera of
// `splatsim render`. Without it (or without `position`) the camera frames the Gaussians.
#include "render/camera.hpp"
#include "scene/keys.hpp"

namespace splatsim {

void register_camera_keys(KeyRegistry& keys);
CameraSpec camera_spec(const Scene& scene);  // the table's values, else the defaults

}  // namespace splatsim
