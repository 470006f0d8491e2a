// nefem — OpenCASCADE adapter internals (mesh/cad only; not installed for users).
#pragma once

#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS_Shape.hxx>

#include <optional>
#include <string>

#include "mesh/cad/model.hpp"

namespace nefem::cad {

struct Model::Impl {
  TopoDS_Shape shape;
  TopTools_IndexedMapOfShape faces, edges, vertices;
};

/// Builds the Model of a shape that is already a solid, a compound of solids, or (when
/// options.allow_open) a shell. `closed_form` overrides BRepGProp's reference figures.
Model build_model(const TopoDS_Shape& shape, const std::string& name, ModelSource source,
                  const std::optional<ReferenceFigures>& closed_form, const LoadOptions& options);

/// Shape and closed-form figures (when they exist) of a built-in model; throws BadInput for an
/// unknown name.
TopoDS_Shape make_builtin_shape(const std::string& name, std::optional<ReferenceFigures>& closed_form);

/// Silences OpenCASCADE's default messenger on stdout (it would corrupt --json output).
void quiet_occt_messages();

}  // namespace nefem::cad
