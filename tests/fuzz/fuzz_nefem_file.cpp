// libFuzzer harness: the .nefem.h5 reader (mesh/io/nefem_file.hpp, io::read) on arbitrary bytes,
// and, for a file it accepts, the embedded B-rep rebuilt as a solver would (io::load_model).
// Seeds: tests/fuzz/corpus/nefem_file (tiny meshes written by `nefem mesh`).
#include <cstddef>
#include <cstdint>

#include "mesh/cad/model.hpp"
#include "mesh/io/nefem_file.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static nefem::fuzz::InputFile input("nefem_file", ".nefem.h5");
  const std::string& path = input.write(data, size);
  try {
    const nefem::io::NefemFile f = nefem::io::read(path);
    const nefem::cad::Model m = nefem::io::load_model(f, path);
    if (m.num_faces() != f.brep_counts.faces)
      nefem::fuzz::finding(path + ": load_model accepted a B-rep whose face count differs");
  } catch (const nefem::Error& e) {
    nefem::fuzz::expect_documented(e, path);
  }
  return 0;
}
