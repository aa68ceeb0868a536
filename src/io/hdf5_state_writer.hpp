#pragma once
// Writes simulation state frames as HDF5 files plus an XDMF index for ParaView.
//
// Each write(frame) produces <out_dir>/state/frame_%05d.h5:
//   /time   scalar double, attribute units = "s"
//   /step   scalar int64  (substeps taken since the start)
//   /frame  scalar int32
//   /objects/<name>/          group, string attribute "solver"
//     x   N x 3     double, units = "m"
//     v   N x 3     double, units = "m/s"
//     F   N x 3 x 3 double, units = "1"  (row-major deformation gradient)
//     connectivity  N int64 = 0..N-1: the XDMF Polyvertex cell list (ParaView's Xdmf3
//                   readers make no cells, so draw nothing, without an explicit one)
//     triangles     M x 3 int64, surface objects only (XPBD cloth, soft-body surfaces): particle indices per triangle
//     tets          K x 4 int64, XPBD soft bodies only: particle indices per tetrahedron
//     rho, p        N double (kg/m^3, Pa), SPH fluids only: density and pressure per particle
// and then rewrites <out_dir>/state.xdmf: an XDMF 3 Temporal Collection with one
// Grid per frame written so far (a Spatial Collection of one Polyvertex Uniform grid
// per object with particles; v as a Vector and F as a Tensor node attribute),
// referencing the .h5 files by relative path so the run opens as a time series.
//
// Both files are written to <name>.tmp and renamed into place, so a reader never
// sees a partial file and frames already written stay valid if the run fails later.
// Any failure removes the temp file and throws std::runtime_error naming the path.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "io/state_frame.hpp"

namespace splatsim {

class Hdf5StateWriter {
 public:
  explicit Hdf5StateWriter(std::string out_dir);

  // Writes one frame (see above). Rewriting a frame number already written replaces
  // its file and its XDMF entry.
  void write(const StateFrame& frame);

  const std::string& out_dir() const { return out_dir_; }
  // "state/frame_%05d.h5" relative to out_dir.
  static std::string frame_file_name(int frame);
  // The XDMF index of the frames written so far, as text, and its restoration: a resumed run
  // continues the index of the run it resumes (world/checkpoint.hpp).
  std::string index() const;
  void restore_index(const std::string& text);

 private:
  struct WrittenObject {
    std::string name;
    std::size_t count = 0;
  };
  struct WrittenFrame {
    int frame = 0;
    double time = 0;
    std::vector<WrittenObject> objects;
  };

  void write_h5(const StateFrame& frame, const std::string& final_path) const;
  void write_xdmf() const;

  std::string out_dir_;
  std::vector<WrittenFrame> frames_;  // in the order written
};

}  // namespace splatsim
