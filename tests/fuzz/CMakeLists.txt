# Fuzz harnesses (README "Sanitizers and fuzzing"). In a NEFEM_FUZZ build (clang, build-fuzz,
# `./run fuzz SECONDS`) each is a libFuzzer executable, fuzz_<name>. In a normal build each is
# linked with replay_main.cpp instead, and ctest replays its committed seeds (corpus/<name>) and
# the inputs that once were findings (tests/data/fuzz/<name>_*), also under the sanitizers.
set(NEFEM_FUZZ_HARNESSES nefem_file spacing cad)
foreach(name IN LISTS NEFEM_FUZZ_HARNESSES)
  if(NEFEM_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${name} fuzz_${name}.cpp replay_main.cpp)
    file(GLOB findings CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/data/fuzz/${name}_*)
    add_test(NAME "fuzz: the ${name} harness replays its corpus without a finding"
      COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${findings})
    set_tests_properties("fuzz: the ${name} harness replays its corpus without a finding"
      PROPERTIES TIMEOUT 300)
  endif()
  target_link_libraries(fuzz_${name} PRIVATE nefem)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -Wall -Wextra)
  nefem_sanitizer_hooks(fuzz_${name})
endforeach()
