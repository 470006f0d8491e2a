cmake_minimum_required(VERSION 3.25)
# deal.II (solver_bridge only) must be found before project(): deal_ii_initialize_cached_variables
# seeds the cached build type, compiler and flags (DESIGN.md §9). It would default the build type
# to Debug (the Debian package has both flavours), so Release is cached first.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_package(deal.II 9.4 REQUIRED HINTS /usr/share/cmake/deal.II)
deal_ii_initialize_cached_variables()
project(nefem VERSION 0.1.0 LANGUAGES CXX)
# deal_ii_initialize_cached_variables also caches CMAKE_CXX_FLAGS_RELEASE as "" (deal.II adds its
# own flags only to the targets of deal_ii_setup_target), which left every other target of a
# fresh Release build at -O0: 6-70x slower (bench/bench_quadrature.cpp). Restore CMake's default.
if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT CMAKE_CXX_FLAGS_RELEASE)
  set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG" CACHE STRING "Flags used by the compiler during release builds." FORCE)
endif()

# C++20 for the library and the tool; the deal.II bridge (added later) compiles as C++17.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(NEFEM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(NEFEM_BUILD_BENCH "Build the benchmarks" ON)

# Sanitizers and fuzzing (README "Sanitizers and fuzzing"). NEFEM_SANITIZE instruments every
# target (`./run test`'s second build, build-asan: address,undefined); UB is fatal, so a report
# fails the test that triggered it. NEFEM_FUZZ (clang only; `./run fuzz`, build-fuzz) adds
# libFuzzer's coverage instrumentation and builds the harnesses of tests/fuzz. Every executable
# of such a build gets tests/sanitizers/hooks.cpp: the runtime options and the suppressions
# (tests/sanitizers/lsan.supp), so ctest, the test discovery at build time, the CLI run by tests
# and mpirun's children all run with the same settings.
set(NEFEM_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")
option(NEFEM_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; implies address,undefined)" OFF)
if(NEFEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NEFEM_FUZZ needs clang (libFuzzer): configure with "
      "-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang (Debian: clang, libclang-rt-14-dev)")
  endif()
  if(NOT NEFEM_SANITIZE)
    set(NEFEM_SANITIZE "address,undefined" CACHE STRING "" FORCE)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(NEFEM_SANITIZE)
  add_compile_options(-fsanitize=${NEFEM_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${NEFEM_SANITIZE})
  add_library(nefem_sanitizer_hooks OBJECT tests/sanitizers/hooks.cpp)
  target_compile_definitions(nefem_sanitizer_hooks PRIVATE
    NEFEM_LSAN_SUPPRESSIONS="${PROJECT_SOURCE_DIR}/tests/sanitizers/lsan.supp"
    NEFEM_UBSAN_SUPPRESSIONS="${PROJECT_SOURCE_DIR}/tests/sanitizers/ubsan.supp")
endif()
# Gives an executable the sanitizer hooks (options, suppressions) in a sanitized build.
function(nefem_sanitizer_hooks target)
  if(TARGET nefem_sanitizer_hooks)
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:nefem_sanitizer_hooks>)
  endif()
endfunction()

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCASCADE REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
# CGAL: exact predicates for the remesher's combinatorial decisions (header-only, with GMP).
find_package(CGAL REQUIRED)
# TetGen 1.5 (mesh/volume/tetgen_adapter.cpp only): the interior mesher, opened with dlopen.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY tet REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)
# HDF5 (mesh/io only): the OpenMPI flavour, as deal.II links it (DESIGN.md §9). FindHDF5 and
# FindMPI try-compile C, and the parallel HDF5 headers include mpi.h.
enable_language(C)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "nefem needs the OpenMPI flavour of HDF5 (libhdf5-openmpi-dev), found ${HDF5_C_LIBRARIES}")
endif()
find_package(MPI REQUIRED COMPONENTS C)
# VTK (mesh/io/vtk_render.cpp only: pictures and plots). Debian's VTK 9.1 draws through GLX, so
# it needs an X server (Xvfb when headless; vtk_render.hpp). Only the modules used are requested.
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel CommonExecutionModel
  FiltersExtraction FiltersGeometry RenderingCore RenderingOpenGL2 RenderingFreeType
  RenderingContext2D RenderingContextOpenGL2 ChartsCore ViewsContext2D InteractionStyle IOImage)
find_package(X11 REQUIRED)

# ---------------------------------------------------------------------------------------------
# The library: one shared object, stages in folders (DESIGN.md §2). Third-party headers stay in
# their stage's adapter files; tests/architecture checks that.
file(GLOB NEFEM_CORE_SOURCES CONFIGURE_DEPENDS core/*.cpp)
file(GLOB NEFEM_CAD_SOURCES CONFIGURE_DEPENDS mesh/cad/*.cpp)
file(GLOB NEFEM_SURFACE_SOURCES CONFIGURE_DEPENDS mesh/surface/*.cpp)
file(GLOB NEFEM_VOLUME_SOURCES CONFIGURE_DEPENDS mesh/volume/*.cpp)
file(GLOB NEFEM_QUAD_SOURCES CONFIGURE_DEPENDS quadrature/*.cpp)
file(GLOB NEFEM_IO_SOURCES CONFIGURE_DEPENDS mesh/io/*.cpp)
file(GLOB NEFEM_VERIFICATION_SOURCES CONFIGURE_DEPENDS verification/*.cpp)
# The bridge's C++20 half (it fills solver_bridge/bridge.hpp's plain Mesh); dealii_*.cpp are the
# C++17 deal.II half, in nefem_dealii below.
file(GLOB NEFEM_BRIDGE_SOURCES CONFIGURE_DEPENDS solver_bridge/*.cpp)
list(FILTER NEFEM_BRIDGE_SOURCES EXCLUDE REGEX "/dealii_[^/]*\\.cpp$")
add_library(nefem SHARED ${NEFEM_CORE_SOURCES} ${NEFEM_CAD_SOURCES} ${NEFEM_SURFACE_SOURCES}
  ${NEFEM_VOLUME_SOURCES} ${NEFEM_IO_SOURCES} ${NEFEM_QUAD_SOURCES} ${NEFEM_VERIFICATION_SOURCES}
  ${NEFEM_BRIDGE_SOURCES})
add_library(nefem::nefem ALIAS nefem)
target_include_directories(nefem PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/nefem>)
target_include_directories(nefem SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(nefem PUBLIC Eigen3::Eigen PRIVATE
  TKernel TKMath TKG2d TKG3d TKGeomBase TKBRep TKGeomAlgo TKTopAlgo TKPrim TKBO TKBool
  TKShHealing TKOffset TKFillet TKXSBase TKSTEP TKSTEPBase TKSTEPAttr TKSTEP209 TKIGES
  ${GMSH_LIBRARY} nlohmann_json::nlohmann_json)
target_include_directories(nefem SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(nefem PRIVATE ${HDF5_C_LIBRARIES} MPI::MPI_C CGAL::CGAL ${CMAKE_DL_LIBS})
target_link_libraries(nefem PRIVATE ${VTK_LIBRARIES} X11::X11)
vtk_module_autoinit(TARGETS nefem MODULES ${VTK_LIBRARIES})
target_compile_options(nefem PRIVATE -Wall -Wextra)
set_target_properties(nefem PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
target_compile_definitions(nefem PRIVATE NEFEM_VERSION="${PROJECT_VERSION}")
# TetGen is opened at run time with deep binding (mesh/volume/tetgen_adapter.cpp: Gmsh exports
# a different TetGen under the same symbol names).
set_source_files_properties(mesh/volume/tetgen_adapter.cpp PROPERTIES
  COMPILE_DEFINITIONS "NEFEM_TETGEN_LIBRARY=\"${TETGEN_LIBRARY}\"")

# ---------------------------------------------------------------------------------------------
# The deal.II bridge (solver_bridge/dealii_*.cpp): C++17, it includes only bridge.hpp and deal.II.
# deal_ii_setup_target uses the plain target_link_libraries signature, so this target uses only
# that; its link interface and its flags (-std=c++17, ...), which deal.II's macro makes PUBLIC,
# are then cleared: nefem and deal.II are private to it, and C++20 targets can link it.
file(GLOB NEFEM_DEALII_SOURCES CONFIGURE_DEPENDS solver_bridge/dealii_*.cpp)
add_library(nefem_dealii SHARED ${NEFEM_DEALII_SOURCES})
set_target_properties(nefem_dealii PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF
  VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(nefem_dealii PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/nefem>)
deal_ii_setup_target(nefem_dealii)
target_link_libraries(nefem_dealii nefem)
set_target_properties(nefem_dealii PROPERTIES INTERFACE_COMPILE_OPTIONS "" INTERFACE_COMPILE_DEFINITIONS ""
  INTERFACE_LINK_LIBRARIES "")

# ---------------------------------------------------------------------------------------------
# The command line tool.
file(GLOB NEFEM_APP_SOURCES CONFIGURE_DEPENDS apps/*.cpp)
add_executable(nefem_cli ${NEFEM_APP_SOURCES})
set_target_properties(nefem_cli PROPERTIES OUTPUT_NAME nefem)
target_link_libraries(nefem_cli PRIVATE nefem nefem_dealii nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(nefem_cli PRIVATE NEFEM_VERSION="${PROJECT_VERSION}")
target_compile_options(nefem_cli PRIVATE -Wall -Wextra)
set_target_properties(nefem_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
nefem_sanitizer_hooks(nefem_cli)

# ---------------------------------------------------------------------------------------------
# Install and package export: find_package(nefem) gives nefem::nefem.
install(TARGETS nefem nefem_dealii nefem_cli EXPORT nefemTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY core mesh quadrature solver_bridge verification DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/nefem
  FILES_MATCHING PATTERN "*.hpp")
install(EXPORT nefemTargets NAMESPACE nefem:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nefem)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/nefemConfig.cmake.in
  ${PROJECT_BINARY_DIR}/nefemConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nefem)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/nefemConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/nefemConfig.cmake ${PROJECT_BINARY_DIR}/nefemConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nefem)
export(EXPORT nefemTargets NAMESPACE nefem:: FILE ${PROJECT_BINARY_DIR}/nefemTargets.cmake)

if(NEFEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The fuzz harnesses: libFuzzer executables in a NEFEM_FUZZ build, else corpus replays in ctest.
if(NEFEM_FUZZ OR NEFEM_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()
if(NEFEM_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
