// Test support: the shared CAD files and their reference figures (tests/data/cad/README.md).
#pragma once

#include <string>
#include <vector>

namespace nefem::test {

struct CadReference {
  std::string file;
  int solids, faces, edges, degenerate;
  double min_edge, max_edge;  ///< non-degenerate edges
  double volume, area;        ///< BRepGProp eps 1e-12 (OpenCASCADE 7.6.3)
};

inline std::string cad_path(const std::string& file) {
  return std::string(NEFEM_CAD_DIR) + "/" + file;
}

/// Every file of tests/data/cad with the README's figures. Volumes are of the solid; the
/// ONERA M6 shell is sewn and oriented outward, so its volume is positive here. The sphere face
/// becomes a solid once its shell is closed.
inline const std::vector<CadReference>& cad_references() {
  static const std::vector<CadReference> refs = {
      {"box.brep", 1, 6, 12, 0, 0.1, 0.1, 0.001, 0.06},
      {"cylinder.brep", 1, 3, 3, 0, 300, 628.3185307, 9424777.96076938, 251327.412287183},
      {"cone.brep", 1, 2, 3, 1, 316.227766, 628.3185307, 3141592.65358979, 130761.809193859},
      {"torus.brep", 1, 1, 2, 0, 628.3185307, 2513.274123, 59217626.4065363, 1184352.52813072},
      {"sphere_bspline.brep", 1, 2, 6, 4, 21.99114858, 21.99114858, 1436.75504022838,
       615.752160097879},
      {"sphere_nurbs_face.igs", 1, 1, 3, 2, 3.141592654, 3.141592654, 4.18879020478639,
       12.5663706142423},
      {"plate_six_holes.stp", 1, 18, 48, 0, 15.7079622, 180, 530575.222254929, 70027.4334529376},
      {"screw.step", 1, 10, 22, 0, 1.255860594, 34.0799, 3788.2740173731, 1929.33137785413},
      {"t20_part.step", 1, 21, 48, 0, 1.393474352, 34.55751919, 18384.5045520059, 6365.47630027152},
      {"crank_arm.brep", 2, 53, 138, 2, 0.07551859722, 128.253375, 54074.2680200811,
       24859.0169941425},
      {"pump_nut.brep", 1, 25, 67, 0, 0.00217358695, 100.5309649, 24130.3105554027,
       7080.23283442475},
      // The README's area (123796.229653496) is BRepGProp's, 1.8e-8 off on the upper B-spline
      // face at eps 1e-12 (it agrees with this at eps 1e-14); this is the Green rule's, whose
      // orders 32 and 48 agree to 1e-13 on every face. The volume is still BRepGProp's: the
      // faces leave gaps up to 0.65, so a sum of face cones depends on its apex.
      {"simple_wing.brep", 1, 4, 6, 0, 196.3503302, 345.442766, 1291399.87116164, 123796.233521674},
      // The README's volume and area (34213510.1874298, 1612586.55146518) are BRepGProp's, which
      // stalls at 4.9e-5 and 2.4e-5 on these 47-span patches (its own estimates); these are
      // the tensor rule's (cad::integrate_figures), which every nefem tiling reproduces.
      {"onera_m6_blunt_te.igs", 1, 10, 23, 6, 0.321435994, 1381.368254, 34211184.1977653,
       1612617.76313246},
  };
  return refs;
}

}  // namespace nefem::test
