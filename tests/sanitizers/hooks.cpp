// Sanitizer runtime defaults, linked into every executable of a sanitized build (NEFEM_SANITIZE,
// NEFEM_FUZZ; see the top CMakeLists.txt). The runtimes call these weak hooks at start-up, so
// ctest, Catch2's test discovery at build time, the CLI that tests run and mpirun's children all
// run with the same options; ASAN_OPTIONS, UBSAN_OPTIONS and LSAN_OPTIONS still override them.
//
// UB is compiled recoverable and halts here (halt_on_error=1), so that the suppressions file can
// name third-party reports (a non-recoverable check dies even when suppressed).

extern "C" {

// allocator_may_return_null: a C malloc too large for the sanitizer returns NULL, as glibc's
// does, instead of aborting (HDF5 asks for absurd sizes on damaged files and handles the NULL);
// operator new still reports it, so a huge allocation in nefem remains a finding.
// alloc_dealloc_mismatch=0: libtet is opened with deep binding (mesh/volume/tetgen_adapter.cpp),
// so inside TetGen operator new resolves to libstdc++'s (seen as malloc) and operator delete to
// the sanitizer's: every TetGen run reported malloc/operator delete mismatches on its own
// consistent new/delete pairs. The memory itself stays checked; only that bookkeeping is off.
const char* __asan_default_options() {
  return "detect_leaks=1:allocator_may_return_null=1:alloc_dealloc_mismatch=0:handle_abort=1";
}

const char* __ubsan_default_options() {
  return "print_stacktrace=1:halt_on_error=1:report_error_type=1:"
         "suppressions=" NEFEM_UBSAN_SUPPRESSIONS;
}

const char* __lsan_default_options() {
  return "suppressions=" NEFEM_LSAN_SUPPRESSIONS ":print_suppressions=0";
}

}  // extern "C"
