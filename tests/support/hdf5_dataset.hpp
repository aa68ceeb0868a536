#pragma once
// Reads one dataset of an HDF5 state file as doubles (empty when the file or path is missing):
// how engine-level tests compare the state the CLI wrote.
#include <hdf5.h>

#include <filesystem>
#include <string>
#include <vector>

namespace splatsim::test {

inline std::vector<double> read_dataset(const std::filesystem::path& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return {};
  std::vector<double> v;
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t sp = H5Dget_space(d);
    v.resize(static_cast<size_t>(H5Sget_simple_extent_npoints(sp)));
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(sp);
    H5Dclose(d);
  }
  H5Fclose(f);
  return v;
}

}  // namespace splatsim::test
