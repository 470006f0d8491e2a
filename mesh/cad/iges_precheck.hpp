// A check of an IGES file's section order, made before OpenCASCADE reads it.
//
// OpenCASCADE 7.6.3's IGES parser (the C code of IGESFile: igesread, iges_Psect, iges_curpart,
// iges_newparam) keeps its current directory entry in a static pointer that iges_initfile does
// not reset. When a file's parameter data (P) comes before any directory entry (D), the parser
// files the parameters under the entry left over from the previous IGES file read in the
// process: a pointer into memory already freed, and then into an uninitialised slot of the new
// directory page, whose garbage list pointer iges_newparam writes through (a SEGV in
// iges_newparam, found by tests/fuzz/fuzz_cad.cpp; 43 of the 56 crashes of the second 10-minute
// run). Such a file holds no entity anyway, so nefem refuses it before the parser sees it.
#pragma once

#include <string>

namespace nefem::cad {

/// The line of `path` where OpenCASCADE's IGES reader would take the first parameter-data
/// record (section P) with no directory-entry record (section D) before it, or 0 when there is
/// none. The records are split and classified as OpenCASCADE 7.6.3's iges_lire does (80-column
/// records, letter in column 73 or, failing that, before the trailing sequence number), and a
/// record of an earlier section than the current one is skipped, as igesread skips it.
int iges_parameters_before_directory(const std::string& path);

}  // namespace nefem::cad
