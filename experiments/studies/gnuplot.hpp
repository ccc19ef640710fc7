#pragma once
/// \file gnuplot.hpp
/// Figures through gnuplot (Debian's gnuplot-nox, pngcairo terminal): a study
/// writes its data files and a script, then render() runs it. The PNG is
/// rendered to a temporary name and renamed when complete.
#include <string>

namespace magmas::studies {

/// True when a `gnuplot` executable is on PATH.
bool gnuplot_available();

/// Runs `script` (gnuplot commands; it must `set output` to the placeholder
/// "@OUT@", which is replaced by a temporary path) and renames the result onto
/// `png_path`. The script is kept beside the figure as PNG_PATH.gp so a user
/// can edit and re-run it. Throws InputError if gnuplot is missing or fails.
void render_png(const std::string& png_path, const std::string& script);

}  // namespace magmas::studies
