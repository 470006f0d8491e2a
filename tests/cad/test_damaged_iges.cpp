// mesh/cad: an IGES file whose parameter data come before any directory entry is refused as bad
// input before OpenCASCADE's IGES parser, which writes through the directory entry left over
// from the previous IGES file of the process (mesh/cad/iges_precheck.hpp). The fuzz harness
// tests/fuzz/fuzz_cad.cpp found 43 such inputs (mutations of tests/fuzz/corpus/cad/
// sphere_nurbs_face.igs); the file here is one cut down by hand: the sphere's start and global
// sections, three of its parameter records and a terminate record.
#include <catch2/catch.hpp>

#include <string>

#include "core/error.hpp"
#include "mesh/cad/iges_precheck.hpp"
#include "mesh/cad/model.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/errors.hpp"

using namespace nefem;
using Catch::Matchers::Contains;

namespace {

const std::string kParametersFirst =
    std::string(NEFEM_SOURCE_DIR) + "/tests/data/fuzz/cad_iges_parameters_before_directory.igs";

}  // namespace

TEST_CASE(
    "regression (fuzz): IGES parameter data before any directory entry is BadInput naming the "
    "line, not a segfault in iges_newparam after an earlier IGES file",
    "[cad][iges][fuzz]") {
  // The crash needs an IGES file read before in the same process (its directory entry is the
  // stale one); under ASan the parser then wrote to 0xbebebebebebebebe.
  CHECK(cad::load_model(test::cad_path("sphere_nurbs_face.igs")).num_faces() == 1);
  const std::string what =
      test::message_of_error(ErrorKind::BadInput, [] { (void)cad::load_model(kParametersFirst); });
  CHECK_THAT(what, Contains(kParametersFirst) && Contains("damaged IGES file") &&
                       Contains("line 13") && Contains("re-export"));
}

TEST_CASE("the IGES section-order check refuses no sound IGES file of the test data",
          "[cad][iges]") {
  for (const char* file : {"sphere_nurbs_face.igs", "onera_m6_blunt_te.igs"})
    CHECK(cad::iges_parameters_before_directory(test::cad_path(file)) == 0);
  CHECK(cad::iges_parameters_before_directory(kParametersFirst) == 13);
}
