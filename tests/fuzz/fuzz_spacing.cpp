// libFuzzer harness: the spacing file parser (mesh/surface/spacing.hpp, Spacing::from_json_file)
// on arbitrary bytes; a spacing it accepts must be a usable h(x): finite, positive and never
// below its own min_size() at a few points, near the sources and far away.
// Seeds: tests/fuzz/corpus/spacing (spacing files as docs and tests write them).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "mesh/surface/spacing.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static nefem::fuzz::InputFile input("spacing", ".json");
  const std::string& path = input.write(data, size);
  try {
    const nefem::surface::Spacing s = nefem::surface::Spacing::from_json_file(path);
    const double lo = s.min_size();
    if (!(std::isfinite(lo) && lo > 0))
      nefem::fuzz::finding(path + ": accepted spacing has min_size " + std::to_string(lo));
    for (const nefem::Vec3& x : {nefem::Vec3(0, 0, 0), nefem::Vec3(1, 2, 3),
                                 nefem::Vec3(-0.5, 0.25, 1e3), nefem::Vec3(1e9, -1e9, 1e9)}) {
      const double h = s(x);
      if (!(std::isfinite(h) && h > 0 && h >= lo && h <= s.background()))
        nefem::fuzz::finding(path + ": accepted spacing has h = " + std::to_string(h) +
                             " (min_size " + std::to_string(lo) + ", background " +
                             std::to_string(s.background()) + ")");
    }
  } catch (const nefem::Error& e) {
    nefem::fuzz::expect_documented(e, path);
  }
  return 0;
}
