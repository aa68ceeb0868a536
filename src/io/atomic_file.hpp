#pragma once
#include <string>

namespace splatsim {
// Writes content to path + ".tmp" and renames it over path, so readers never see half a file.
// Throws ResourceError naming the path when the file system refuses (disk full, no folder).
void write_file_atomic(const std::string& path, const std::string& content);
}  // namespace splatsim
