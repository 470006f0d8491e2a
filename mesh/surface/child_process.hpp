// nefem — run a piece of work in a forked child process, so that a crash inside it cannot take
// the caller down.
//
// Gmsh 4.8 throws std::string out of its OpenMP regions on some inputs; an exception that leaves
// an OpenMP region calls std::terminate, which no try/catch can stop (one thread or many: the
// region is entered either way). gmsh_mesh_raw therefore runs Gmsh in a child: the child does
// the work and sends its bytes back through a pipe; a crash of the child (a signal, a
// std::terminate, an exit without a result) becomes Error(MeshingFailure) naming the stage, with
// the terminating exception's message where there is one. A nefem::Error thrown in the child is
// thrown again in the parent with its kind and message.
#pragma once

#include <functional>
#include <string>

namespace nefem::surface {

/// Runs `work` in a forked child and returns the bytes it returned. `stage` names the work in
/// the errors ("model.step: Gmsh surface meshing (dim 2)"). Throws Error(MeshingFailure) when the
/// child crashes, the Error the child threw, or Error(Internal) when no child can be started.
std::string run_in_child(const std::function<std::string()>& work, const std::string& stage);

}  // namespace nefem::surface
