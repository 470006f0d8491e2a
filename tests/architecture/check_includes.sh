#!/usr/bin/env bash
# Each third-party library is included only in its own stage (DESIGN.md §2). Fails listing the
# offending lines.
set -u
cd "$1" || exit 2
fail=0
check() { # pattern allowed-dir-or-file
  local hits
  hits=$(grep -rnE "^\s*#\s*include\s*[<\"]($1)" --include=*.hpp --include=*.cpp --include=*.h \
    core mesh quadrature solver_bridge verification apps 2>/dev/null | grep -vE "^($2)[/:]" || true)
  if [ -n "$hits" ]; then echo "third-party include outside $2:"; echo "$hits"; fail=1; fi
}
# OpenCASCADE headers are named like Foo_Bar.hxx or gp_Pnt.hxx.
check '[A-Za-z0-9]+_[A-Za-z0-9_]*\.hxx|Standard\.hxx' 'mesh/cad'
check 'gmsh' 'mesh/surface'
check 'tetgen' 'mesh/volume'
check 'hdf5|H5' 'mesh/io'
# VTK (vtkFoo.h) and Xlib, which it draws through: only the picture adapter.
check 'vtk[A-Za-z0-9_]*\.h|X11/' 'mesh/io/vtk_render\.cpp'
check 'deal\.II' 'solver_bridge'
check 'CLI/' 'apps'
check 'nlohmann' 'apps|mesh/surface|mesh/io|verification'
exit $fail
