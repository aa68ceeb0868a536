#pragma once
#include <string>

namespace splatsim {
// Writes content to path + ".tmp" and renames it over path, so readers never see half a file.
void write_file_atomic(const std::string& path, const std::string& content);
}  // namespace splatsim
