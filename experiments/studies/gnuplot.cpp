#include "studies/gnuplot.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"

namespace magmas::studies {

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

std::string png_problem(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "missing";
  const std::streamoff size = in.tellg();
  if (size <= 0) return "empty";
  static const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  static const char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', '\xae', '\x42', '\x60', '\x82'};
  char head[8] = {0}, tail[12] = {0};
  in.seekg(0);
  if (size < 8 || !in.read(head, 8) || !std::equal(head, head + 8, kSignature))
    return "not a PNG (no PNG signature at the start)";
  in.seekg(size - 12);
  if (size < 8 + 12 || !in.read(tail, 12) || !std::equal(tail, tail + 12, kIend))
    return "truncated (no IEND chunk at the end; " + std::to_string(size) + " bytes)";
  return "";
}

void render_png(const std::string& png_path, const std::string& script) {
  if (!gnuplot_available())
    throw InputError("cannot draw " + png_path + ": gnuplot is not installed (apt-get install gnuplot-nox)");
  const std::string tmp = png_path + ".tmp." + std::to_string(::getpid()) + ".png";
  auto with_output = [&](const std::string& out) {
    std::string s = script;
    for (std::size_t p = s.find("@OUT@"); p != std::string::npos; p = s.find("@OUT@", p + out.size()))
      s.replace(p, 5, out);
    return s;
  };
  // The kept script draws onto the final name; the one run draws onto a temporary.
  const std::string gp = png_path + ".gp", gp_run = tmp + ".gp";
  write_file_atomic(gp, with_output(png_path));
  write_file_atomic(gp_run, with_output(tmp));
  const std::string cmd = "gnuplot '" + gp_run + "' 2>'" + png_path + ".log'";
  const int rc = std::system(cmd.c_str());
  std::remove(gp_run.c_str());
  if (rc != 0) {
    std::remove(tmp.c_str());
    throw InputError("gnuplot failed on " + gp + " (see " + png_path + ".log)");
  }
  if (const std::string problem = png_problem(tmp); !problem.empty()) {
    std::remove(tmp.c_str());
    throw std::runtime_error("gnuplot exited 0 but the figure " + png_path + " is " + problem +
                             " (disk full?); not published (gnuplot's messages: " + png_path + ".log)");
  }
  std::remove((png_path + ".log").c_str());
  if (std::rename(tmp.c_str(), png_path.c_str()) != 0)
    throw InputError("cannot rename the figure onto " + png_path);
}

}  // namespace magmas::studies
