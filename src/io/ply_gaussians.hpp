#pragma once
// 3D Gaussian Splatting .ply files (the INRIA layout, as trained models and viewers use).
//
// Reading: format binary_little_endian, binary_big_endian or ascii 1.0; every scalar property
// type (char/int8 .. double/float64) is converted to float. The vertex element must be present
// and must have x y z scale_0..2 rot_0..3; f_dc_0..2 (default 0), opacity (default logit 0) and
// nx ny nz are optional; f_rest_* must number 0, 9, 24 or 45 (SH degree 0..3). Every other
// vertex property is carried as an extra, in file order. Elements before the vertex element
// are skipped (unless they have list properties); elements after it are ignored. Values are
// kept exactly as stored (quaternions are not normalised). Malformed files raise InputError
// naming the path and the reason; sizes are validated before anything is allocated.
//
// Writing: binary_little_endian 1.0, all float, in the INRIA order x y z [nx ny nz] f_dc_0..2
// f_rest_0..K-1 opacity scale_0..2 rot_0..3 then the extras. The file is written to
// path + ".tmp" and renamed over path, so a reader never sees a partial file.
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"

namespace splatsim {

// `warnings`, when given, receives what was read but is suspect (each naming the file and a
// count): no opacity property (every Gaussian gets logit 0, opacity 0.5), bytes after the
// declared elements of a binary file (ignored).
GaussianCloud read_gaussian_ply(const std::string& path, std::vector<std::string>* warnings = nullptr);

// Throws InputError if the file cannot be written (the temporary is removed), and
// std::invalid_argument if the cloud's arrays do not match its count / SH degree or an extra
// has an empty, duplicate or whitespace-containing name.
void write_gaussian_ply(const std::string& path, const GaussianCloud& cloud);

}  // namespace splatsim
