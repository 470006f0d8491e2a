#include "mesh/volume/volume_mesh.hpp"

namespace nefem::volume {

const char* to_string(TetKind k) {
  switch (k) {
    case TetKind::Straight: return "straight";
    case TetKind::FaceCone: return "face-cone";
    case TetKind::Split: return "split";
  }
  return "straight";
}

}  // namespace nefem::volume
