#include "studies/gnuplot.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"

namespace magmas::studies {

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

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
  std::remove((png_path + ".log").c_str());
  if (std::rename(tmp.c_str(), png_path.c_str()) != 0)
    throw InputError("cannot rename the figure onto " + png_path);
}

}  // namespace magmas::studies
