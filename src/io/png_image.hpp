#pragma once
// 8-bit RGB PNG files (libpng). Host only.
#include <cstdint>
#include <string>
#include <vector>

namespace splatsim {

// rgb: width * height * 3 bytes, row-major, top row first. Written to path + ".tmp" and renamed.
// Throws InputError naming the path when the file cannot be written.
void write_png_rgb8(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb);

// Colour floats -> bytes: 3DGS colours are display values already, so this clamps to [0, 1] and
// rounds (v * 255 + 0.5); no gamma.
std::vector<std::uint8_t> to_rgb8(const std::vector<float>& rgb);

}  // namespace splatsim
