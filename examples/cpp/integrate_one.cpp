// Integrates 1 over the domain of a .nefem.h5 mesh, with the exact (NEFEM) geometry: the result
// is the domain's volume, which the file also records as its reference figure.
//
//   integrate_one FILE.nefem.h5 [ORDER]
//
// With the file's precomputed element rules (`nefem mesh ... --order Q`), sums their weights (of
// order ORDER if given, else of the highest order stored). Otherwise rebuilds the B-rep from the
// file (io::load_model) and the element rules on the mesh (quad::ElementRules), at ORDER
// (default 4). Prints "key: value" lines; exits with nefem's exit codes on errors.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/io/nefem_file.hpp"
#include "quadrature/element_rules.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s FILE.nefem.h5 [ORDER]\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  const int order = argc == 3 ? std::atoi(argv[2]) : 0;
  if (argc == 3 && order < 1) {
    std::fprintf(stderr, "%s: ORDER must be an integer >= 1\n", argv[2]);
    return 2;
  }
  try {
    const nefem::io::NefemFile f = nefem::io::read(path);

    const nefem::io::PrecomputedRules* stored = nullptr;
    for (const nefem::io::PrecomputedRules& r : f.rules)
      if (order == 0 || r.order == order) stored = &r;  // orders increase: the last is the highest

    double volume = 0;
    std::size_t points = 0;
    int used_order = 0;
    std::string source;
    if (stored) {
      for (double w : stored->element_weights) volume += w;
      points = stored->element_weights.size();
      used_order = stored->order;
      source = "precomputed";
    } else {
      // The Model and the mesh must outlive the rules (the rules point into both).
      const nefem::cad::Model model = nefem::io::load_model(f, path);
      const nefem::quad::ElementRules rules(model, f.mesh);
      used_order = order > 0 ? order : 4;
      for (int t = 0; t < rules.num_tets(); ++t) {
        const nefem::quad::VolumeRule q = rules.element_rule(t, used_order);
        for (double w : q.weights) volume += w;
        points += q.weights.size();
      }
      source = "built";
    }
    std::printf("file: %s\n", path.c_str());
    std::printf("tets: %zu\n", f.mesh.tets.size());
    std::printf("rules: %s order %d, %zu points\n", source.c_str(), used_order, points);
    std::printf("volume: %.17g\n", volume);
    std::printf("reference_volume: %.17g\n", f.ref_volume);
    if (f.ref_volume > 0) std::printf("rel_error: %.3g\n", std::abs(volume - f.ref_volume) / f.ref_volume);
    return 0;
  } catch (const nefem::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return nefem::exit_code(e.kind());
  }
}
