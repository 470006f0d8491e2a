// The IGES section-order check (iges_precheck.hpp). The record reader follows OpenCASCADE
// 7.6.3's iges_lire (IGESFile/liriges.c, mode "not FNES", as IGESControl_Reader reads) step by
// step, on the same C stdio calls and one reused 100-character buffer, so that it sees the
// records the parser sees: a line longer than 80 characters is two records, a blank line none,
// and a record shorter than the last one keeps the last one's tail in the buffer.
#include "mesh/cad/iges_precheck.hpp"

#include <cstdio>
#include <cstring>
#include <memory>

namespace nefem::cad {
namespace {

// iges_lire's section number of a letter (S, G, D, P, T: 1..5), or 0.
int section_of(char c) {
  const char* p = c != '\0' ? std::strchr("SGDPT", c) : nullptr;
  return p ? static_cast<int>(p - "SGDPT") + 1 : 0;
}

// One record: 1..5 its section, 0 the end of the file, -1 a record the parser does not take.
// `start` is set to the file offset where the record's text begins.
int read_record(std::FILE* f, int& numsec, char line[100], long& start) {
  for (;;) {
    if (numsec == 0) line[72] = line[79] = ' ';
    // Up to two tries: the first line of an FNES file (no 'S' in column 73) is skipped.
    for (int attempt = 0; attempt < 2; ++attempt) {
      line[0] = '\0';
      while (std::fgets(line, 2, f) && (line[0] == '\r' || line[0] == '\n')) {
      }
      start = std::ftell(f) - 1;
      if (!std::fgets(&line[1], 80, f)) return 0;
      if (!(numsec == 0 && line[72] != 'S' && line[79] == ' ')) break;
    }
    if (std::feof(f)) return 0;
    if (char* eof = std::strchr(line, 0x1A)) {
      *eof = '\0';
      return 0;
    }
    if (line[0] == '\0' || line[0] == '\n' || line[0] == '\r') continue;

    int result = 0;
    if (std::sscanf(&line[73], "%d", &result) == 1) {
      numsec = result;
      if (const int s = section_of(line[72])) {
        line[72] = '\0';
        return s;
      }
      // Column 73 empty: a record shifted left by one (a lost leading '.') is shifted back.
      if (std::strlen(line) == 80 && (line[79] == '\n' || line[79] == '\r') && line[0] >= '0' &&
          line[0] <= '9') {
        int index = 1;
        while (line[index] >= '0' && line[index] <= '9') ++index;
        if (line[index] == 'D' || line[index] == 'd') {
          for (index = 79; index > 0; --index) line[index] = line[index - 1];
          line[0] = '.';
        }
        if (const int s = section_of(line[72])) {
          line[72] = '\0';
          return s;
        }
      }
    }
    // Not in the standard columns: the letter before the trailing sequence number.
    int i = static_cast<int>(std::strlen(line));
    while ((line[i] == '\0' || line[i] == '\n' || line[i] == '\r' || line[i] == ' ') && i > 0) --i;
    if (i != static_cast<int>(std::strlen(line))) line[i + 1] = '\0';
    while (line[i] >= '0' && line[i] <= '9' && i > 0) --i;
    if (std::sscanf(&line[i + 1], "%d", &result) != 1) return -1;
    numsec = result;
    while (line[i] == ' ' && i > 0) --i;
    if (const int s = section_of(line[i])) {
      line[i] = '\0';
      return s;
    }
    return -1;
  }
}

}  // namespace

int iges_parameters_before_directory(const std::string& path) {
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "r"),
                                                          &std::fclose);
  if (!f) return 0;  // the reader reports the file it cannot open
  char line[100] = {};
  int numsec = 0, current = 0;
  long start = 0;
  bool directory = false;
  for (;;) {
    const int s = read_record(f.get(), numsec, line, start);
    if (s == 0) return 0;
    // igesread skips a record of an earlier section, and gives up on a bad first record.
    if (s < 0 || s < current) {
      if (current == 0) return 0;
      continue;
    }
    current = s;
    if (s == 3) directory = true;
    if (s == 4 && !directory) break;
  }
  // The line of the record's first character.
  std::rewind(f.get());
  int lineno = 1;
  for (long k = 0; k < start; ++k)
    if (std::fgetc(f.get()) == '\n') ++lineno;
  return lineno;
}

}  // namespace nefem::cad
