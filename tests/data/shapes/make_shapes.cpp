// Generates the hand-built remeshing cases of tests/surface/test_remesh_cases.cpp (issue 3):
//   step.brep       a 2 x 1 x 0.5 block with a 0.02 step across its top (the step's riser is a
//                   0.02-wide face between two top faces)
//   u_channel.brep  a 2 x 1 x 0.5 block with a groove 0.04 wide and 0.04 deep across its top (the
//                   paper's Figure 4: a traversing triangle would span both walls)
//   plate_hole.brep a 2 x 1 x 0.05 plate with a hole of radius 0.03 through it (Figure 5: sub-edges
//                   near the hole's circle)
//   corner_chamfer.brep a 2 x 1 x 0.5 block with one corner cut off 0.03 from it (a small
//                   triangular face at a corner, which one triangle covers whole)
// Not part of the build. Rebuild the files with (OpenCASCADE 7.6, Debian 12):
//   g++ -std=c++17 -I/usr/include/opencascade make_shapes.cpp -o make_shapes -lTKernel -lTKMath \
//     -lTKG2d -lTKG3d -lTKGeomBase -lTKBRep -lTKGeomAlgo -lTKTopAlgo -lTKPrim -lTKBO -lTKBool \
//     -lTKShHealing \
//     && ./make_shapes
#include <BRepAlgoAPI_Cut.hxx>
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepPrimAPI_MakeHalfSpace.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepTools.hxx>
#include <ShapeUpgrade_UnifySameDomain.hxx>
#include <gp_Pln.hxx>
#include <gp_Ax2.hxx>

static TopoDS_Shape unify(const TopoDS_Shape& s) {
  ShapeUpgrade_UnifySameDomain u(s, true, true, false);
  u.Build();
  return u.Shape();
}

int main() {
  const TopoDS_Shape block = BRepPrimAPI_MakeBox(2.0, 1.0, 0.5).Shape();
  const TopoDS_Shape riser = BRepPrimAPI_MakeBox(gp_Pnt(1.0, 0, 0), 1.0, 1.0, 0.52).Shape();
  BRepTools::Write(unify(BRepAlgoAPI_Fuse(block, riser).Shape()), "step.brep");
  const TopoDS_Shape groove = BRepPrimAPI_MakeBox(gp_Pnt(0.98, -0.1, 0.46), 0.04, 1.2, 0.1).Shape();
  BRepTools::Write(unify(BRepAlgoAPI_Cut(block, groove).Shape()), "u_channel.brep");
  const TopoDS_Shape plate = BRepPrimAPI_MakeBox(2.0, 1.0, 0.05).Shape();
  const TopoDS_Shape hole =
      BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(1.0, 0.5, -0.1), gp::DZ()), 0.03, 0.3).Shape();
  BRepTools::Write(unify(BRepAlgoAPI_Cut(plate, hole).Shape()), "plate_hole.brep");
  // The corner (2, 1, 0.5) cut off by the plane x + y + z = 3.5 - 0.03 (a small triangle).
  const gp_Pln cut(gp_Pnt(2.0 - 0.03, 1.0, 0.5), gp_Dir(1, 1, 1));
  const TopoDS_Shape beyond =
      BRepPrimAPI_MakeHalfSpace(BRepBuilderAPI_MakeFace(cut).Face(), gp_Pnt(3, 3, 3)).Solid();
  BRepTools::Write(unify(BRepAlgoAPI_Cut(block, beyond).Shape()), "corner_chamfer.brep");
  return 0;
}
