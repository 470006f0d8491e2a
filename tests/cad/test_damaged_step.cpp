// mesh/cad: damaged STEP files are refused as bad input before OpenCASCADE's entity checks and
// translator, which dereference the null entities and lists its parser leaves behind. The fuzz
// harness tests/fuzz/fuzz_cad.cpp found the files of tests/data/fuzz (mutations of
// tests/fuzz/corpus/cad/box.step).
#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "tests/support/temp_dir.hpp"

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

TEST_CASE(
    "regression (fuzz): an empty DIRECTION is BadInput naming the entity, not a segfault in "
    "StepGeom_Direction::NbDirectionRatios while OpenCASCADE checks the model",
    "[cad][step][fuzz]") {
  // "#109 = DIRECTION('',());" is the whole of the fuzz input, cut down (its other damage gave
  // parse failures, which now refuse it too). It parses without a failure, and
  // XSControl_Reader::ReadFile ran RWStepGeom_RWDirection::Check on the null list of ratios
  // (IFSelect_WorkSession::SetModel) before nefem could look at the model.
  const std::string path = fuzz_data("cad_step_empty_direction_ratios.step");
  CHECK_THAT(load_error(path), Contains(path) && Contains("entity #109") &&
                                   Contains("direction_ratios empty") && Contains("re-export"));
}

TEST_CASE(
    "a STEP list that OpenCASCADE's entity checks read, left empty, is BadInput naming the "
    "entity, not a segfault in the check",
    "[cad][step]") {
  // "()" parses without a failure but leaves the entity's array null: DIRECTION, EDGE_LOOP and
  // the knots of a B-spline curve crashed RWStepGeom_RWDirection, RWStepShape_RWEdgeLoop and
  // RWStepGeom_RWBSplineCurveWithKnots::Check.
  std::ifstream in(std::string(NEFEM_CAD_DIR) + "/screw.step");
  const std::string screw{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const test::TempDir dir("nefem_empty_step_list");
  const struct {
    const char *from, *to, *entity, *list;
  } cases[] = {
      {"#52 = DIRECTION('',(0.E+000,1.,0.E+000));", "#52 = DIRECTION('',());", "#52",
       "direction_ratios"},
      {"#16 = EDGE_LOOP('',(#17,#136,#186,#214));", "#16 = EDGE_LOOP('',());", "#16", "edge_list"},
      {"(4,2,2,2,2,3,2,2,2,2,4),(-9.753048731913,\n    -8.657376849694,-4.328688424847,"
       "-2.164344212423,-1.082172106212,\n    0.E+000,1.082172106212,2.164344212423,"
       "4.328688424847,8.657376849694,\n    9.753048731913)",
       "(4,2,2,2,2,3,2,2,2,2,4),()", "#24", "knots"},
  };
  for (const auto& c : cases) {
    const std::size_t at = screw.find(c.from);
    REQUIRE(at != std::string::npos);
    const std::string path = dir / (std::string(c.list) + ".step");
    std::ofstream(path) << screw.substr(0, at) << c.to << screw.substr(at + std::strlen(c.from));
    CHECK_THAT(load_error(path), Contains(path) && Contains(std::string("entity ") + c.entity) &&
                                     Contains(std::string("list ") + c.list + " empty"));
  }
}
