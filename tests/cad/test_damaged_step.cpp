// mesh/cad: damaged STEP files are refused as bad input before OpenCASCADE's translator, which
// dereferences the null entities its parser leaves behind. The fuzz harness
// tests/fuzz/fuzz_cad.cpp found both files (mutations of tests/fuzz/corpus/cad/box.step).
#include <catch2/catch.hpp>

#include <string>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"

using namespace nefem;
using Catch::Matchers::Contains;

namespace {

std::string load_error(const std::string& path) {
  try {
    (void)cad::load_model(path);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::BadInput);
    return e.what();
  }
  FAIL("load_model accepted " << path);
  return {};
}

std::string fuzz_data(const std::string& name) {
  return std::string(NEFEM_SOURCE_DIR) + "/tests/data/fuzz/" + name;
}

}  // namespace

TEST_CASE(
    "regression (fuzz): a STEP list cut short is BadInput naming the line, not a segfault in "
    "StepToGeom::MakeDirection",
    "[cad][step][fuzz]") {
  // Entities #201..#269 are gone and #200's list runs into the next line: the VECTOR's
  // DIRECTION became a null handle that OpenCASCADE 7.6.3 dereferenced.
  const std::string path = fuzz_data("cad_step_unterminated_list_null_direction.step");
  CHECK_THAT(load_error(path), Contains(path) && Contains("damaged STEP file") &&
                                   Contains("Line 237") && Contains("re-export"));
}

TEST_CASE(
    "regression (fuzz): a STEP reference with a bad character is BadInput naming the line, "
    "not a segfault in StepShape_FaceBound::Bound",
    "[cad][step][fuzz]") {
  // "#331 = ADVANCED_FACE('',(#3:2),#72,.F.);": the face's bound list became a null entity.
  const std::string path = fuzz_data("cad_step_bad_reference_null_face_bound.step");
  CHECK_THAT(load_error(path), Contains(path) && Contains("Line 392"));
}

TEST_CASE("the parse check refuses no sound STEP file of the test data", "[cad][step]") {
  for (const char* file : {"plate_six_holes.stp", "screw.step", "t20_part.step"}) {
    const cad::Model m = cad::load_model(std::string(NEFEM_CAD_DIR) + "/" + file);
    CHECK(m.closed());
  }
}
