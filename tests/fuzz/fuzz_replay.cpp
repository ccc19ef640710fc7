// Replays the committed corpus (tests/fuzz/corpus/<target>/*) through the fuzz targets'
// functions (fuzz_targets.hpp), in the normal and the ASan+UBSan test suite: an input that
// once crashed, leaked or tripped a sanitizer stays fixed. Usage: fuzz_replay CORPUS_DIR.
// Exit 0 when every target has files and every file was read (a crash aborts).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_targets.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_replay CORPUS_DIR\n");
    return 2;
  }
  int status = 0;
  for (const auto& t : magmas::fuzz::targets()) {
    const fs::path dir = fs::path(argv[1]) / t.name;
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    }
    std::printf("%-17s %zu inputs replayed\n", t.name.c_str(), files.size());
    if (files.empty()) {
      std::fprintf(stderr, "fuzz_replay: no input in %s\n", dir.c_str());
      status = 1;
    }
  }
  return status;
}
