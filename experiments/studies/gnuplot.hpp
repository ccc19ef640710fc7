#pragma once
/// \file gnuplot.hpp
/// Figures through gnuplot (Debian's gnuplot-nox, pngcairo terminal): a study
/// writes its data files and a script, then render() runs it. The PNG is
/// rendered to a temporary name, checked whole (png_problem) and renamed when
/// complete: gnuplot exits 0 with a truncated PNG when the disk fills up, and
/// such a figure must not be published.
#include <string>

namespace magmas::studies {

/// True when a `gnuplot` executable is on PATH.
bool gnuplot_available();

/// Empty when `path` is a whole PNG file: not empty, the 8-byte PNG signature first and
/// the IEND chunk (length 0, "IEND", its CRC) as its last 12 bytes. Otherwise what is
/// wrong ("missing", "empty", "not a PNG (no signature)", "truncated (no IEND chunk at the
/// end)"). Only the two ends are read; the chunks between are not checked.
std::string png_problem(const std::string& path);

/// Runs `script` (gnuplot commands; it must `set output` to the placeholder
/// "@OUT@", which is replaced by a temporary path) and renames the result onto
/// `png_path`. The script is kept beside the figure as PNG_PATH.gp so a user
/// can edit and re-run it. Throws InputError if gnuplot is missing or fails, and
/// std::runtime_error (exit 1: the run failed, nothing is published) if gnuplot
/// succeeded but the PNG is not whole (png_problem; a full disk).
void render_png(const std::string& png_path, const std::string& script);

}  // namespace magmas::studies
