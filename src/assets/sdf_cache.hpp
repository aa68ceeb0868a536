#pragma once
// A disk cache of baked signed distance fields: a robot's collision meshes or a scene's collider
// take seconds to bake and are the same on every run. The key is a 64-bit FNV-1a hash of the
// mesh (vertices and faces, bit for bit) and every bake option, so any change re-bakes. Files
// live in $SPLATSIM_CACHE_DIR, else $XDG_CACHE_HOME/splatsim/sdf, else ~/.cache/splatsim/sdf,
// written atomically. An unreadable, truncated or mismatching file is ignored (and replaced);
// failing to write one only costs the next run a bake.
#include <cstdint>
#include <ostream>
#include <string>

#include "assets/sdf_bake.hpp"

namespace splatsim {

// bake_sdf, through the cache. `cached` (optional) says whether the grid came from disk. A bake
// that misses the cache is reported on the progress stream (set_sdf_bake_progress) as
// "splatsim: baking SDF for <label> ... <seconds> s"; a cache hit prints nothing.
SdfBake bake_sdf_cached(const TriMesh& mesh, const SdfBakeOptions& options, bool* cached = nullptr,
                        const std::string& label = "a mesh");

// Where bakes are reported (the CLI: stderr, unless --quiet); null, the default, prints nothing.
// Not thread-safe: set it before baking starts.
void set_sdf_bake_progress(std::ostream* out);

std::uint64_t sdf_cache_key(const TriMesh& mesh, const SdfBakeOptions& options);
std::string sdf_cache_dir();  // empty when no directory can be named

}  // namespace splatsim
