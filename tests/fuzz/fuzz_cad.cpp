// libFuzzer harness: the CAD loader (mesh/cad/model.hpp, cad::load_model) on arbitrary bytes.
// The format follows the content, as a file of that kind would be named: STEP (ISO-10303-21
// header) as .step, OpenCASCADE BREP ("CASCADE Topology") as .brep, anything else as .igs.
// Open shells are accepted (--allow-open), so the whole model building runs on them too; a
// loaded model must round-trip through its BREP text (what a .nefem.h5 file embeds).
// Seeds: tests/fuzz/corpus/cad (tiny BREP, STEP and IGES models).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mesh/cad/model.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static nefem::fuzz::InputFile step("cad", ".step"), brep("cad", ".brep"), iges("cad", ".igs");
  const std::string_view head(reinterpret_cast<const char*>(data),
                              std::min<std::size_t>(size, 256));
  nefem::fuzz::InputFile& input = head.find("ISO-10303-21") != std::string_view::npos       ? step
                                  : head.find("CASCADE Topology") != std::string_view::npos ? brep
                                                                                            : iges;
  const std::string& path = input.write(data, size);
  try {
    nefem::cad::LoadOptions options;
    options.allow_open = true;
    const nefem::cad::Model m = nefem::cad::load_model(path, options);
    // The copy a .nefem.h5 file embeds must rebuild the same model (io::load_model relies on it).
    const nefem::cad::Model again =
        nefem::cad::load_brep_text(nefem::cad::brep_text(m), path, options);
    if (again.num_faces() != m.num_faces() || again.num_edges() != m.num_edges() ||
        again.num_vertices() != m.num_vertices())
      nefem::fuzz::finding(path + ": the model's BREP text rebuilds other entity counts");
  } catch (const nefem::Error& e) {
    nefem::fuzz::expect_documented(e, path);
  }
  return 0;
}
