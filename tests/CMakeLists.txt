find_package(Catch2 2 REQUIRED)
include(Catch)

# Test data: the real CAD files (copied from ../shared/cad with their README and provenance).
set(NEFEM_CAD_DIR ${PROJECT_SOURCE_DIR}/tests/data/cad)

add_library(nefem_test_main OBJECT main.cpp)
target_link_libraries(nefem_test_main PUBLIC Catch2::Catch2)

# One Catch2 executable per library folder; each TEST_CASE becomes a ctest case.
function(nefem_test_folder name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${name} ${srcs} $<TARGET_OBJECTS:nefem_test_main>)
  target_link_libraries(test_${name} PRIVATE nefem Catch2::Catch2 ${ARGN})
  nefem_sanitizer_hooks(test_${name})
  target_compile_definitions(test_${name} PRIVATE
    NEFEM_CAD_DIR="${NEFEM_CAD_DIR}" NEFEM_CLI="$<TARGET_FILE:nefem_cli>"
    NEFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " PROPERTIES TIMEOUT 600)
endfunction()

nefem_test_folder(core)
nefem_test_folder(cad)
nefem_test_folder(surface)
nefem_test_folder(volume nlohmann_json::nlohmann_json)
if(TARGET test_volume)
  add_dependencies(test_volume nefem_cli)
endif()
nefem_test_folder(quadrature)
nefem_test_folder(apps nlohmann_json::nlohmann_json)
if(TARGET test_io)
  add_dependencies(test_io nefem_cli)
endif()
if(TARGET test_apps)
  add_dependencies(test_apps nefem_cli)
endif()
nefem_test_folder(io)
nefem_test_folder(solver_bridge nefem_dealii nlohmann_json::nlohmann_json)
if(TARGET test_solver_bridge)
  add_dependencies(test_solver_bridge nefem_cli)
endif()

add_test(NAME "architecture: third-party headers only in their adapters"
  COMMAND ${PROJECT_SOURCE_DIR}/tests/architecture/check_includes.sh ${PROJECT_SOURCE_DIR})
