#include "studies/report.hpp"

#include <magmas_report_assets.hpp>  // generated in the build tree from report_assets/ (experiments/CMakeLists.txt)

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "magmas/control/trajectory.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/table_file.hpp"
#include "magmas/model/dynamics.hpp"

#ifndef MAGMAS_VERSION
#define MAGMAS_VERSION "unknown"
#endif

namespace magmas::studies {

namespace {

using nlohmann::json;

/// `v` rounded to 6 significant digits: short in the JSON, well below a pixel.
double round6(double v) {
  if (!std::isfinite(v)) return 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

std::string joined(const char* const* parts) {
  std::string s;
  for (; *parts != nullptr; ++parts) s += *parts;
  return s;
}

/// Column indices of what the animation needs, in a simulator log or a plan trajectory.
struct Columns {
  int t = -1;
  std::vector<int> q, attitude, thrust;
};

Columns find_columns(const MagmasModel& model, const io::NumericTable& table) {
  Columns c;
  c.t = table.column("t");
  const int n = model.n(), m = model.m(), k = model.k();
  // simulator log: q1..q(n+m), theta_ar<r>; plan trajectory: theta<i>, delta<i>, attitude<r>
  const bool log = table.column("q1") >= 0;
  // Names built by append: "literal" + std::string trips gcc 12's -Wrestrict false positive.
  auto name = [](const char* prefix, int index) { return std::string(prefix).append(std::to_string(index)); };
  for (int i = 0; i < n + m; ++i)
    c.q.push_back(table.column(log ? name("q", i + 1) : i < n ? name("theta", i + 1) : name("delta", i - n + 1)));
  for (int r = 0; r < k; ++r) {
    c.attitude.push_back(table.column(name(log ? "theta_ar" : "attitude", r + 1)));
    c.thrust.push_back(table.column(name("thrust", r + 1)));
  }
  auto missing = [&](int idx) { return idx < 0; };
  if (c.t < 0 || std::any_of(c.q.begin(), c.q.end(), missing) ||
      std::any_of(c.attitude.begin(), c.attitude.end(), missing) ||
      std::any_of(c.thrust.begin(), c.thrust.end(), missing))
    throw InputError(table.source + ": a report needs the columns t, q1..q" + std::to_string(n + m) +
                     " (or theta<i>, delta<i>), theta_ar<r> (or attitude<r>) and thrust<r> for r = 1.." +
                     std::to_string(k) + " of the model (n = " + std::to_string(n) + ", m = " + std::to_string(m) +
                     ", k = " + std::to_string(k) + ")");
  if (table.rows.empty()) throw InputError(table.source + ": no rows to animate");
  return c;
}

/// Row indices at most `rate` per second of the time column, first and last included.
std::vector<std::size_t> decimate(const io::NumericTable& table, int t_col, double rate) {
  std::vector<std::size_t> rows;
  double next = -1e300;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const double t = table.rows[i][static_cast<std::size_t>(t_col)];
    if (t >= next - 1e-9) {
      rows.push_back(i);
      next = t + 1.0 / rate;
    }
  }
  if (!table.rows.empty() && rows.back() != table.rows.size() - 1) rows.push_back(table.rows.size() - 1);
  return rows;
}

json frames_json(const MagmasModel& model, const io::NumericTable& table, const Columns& c, double rate) {
  MagmasData<double> data(model);
  Eigen::VectorXd q(model.nq());
  json t = json::array(), joints = json::array(), angle = json::array(), delta = json::array(), att = json::array(),
       thrust = json::array(), tip = json::array();
  for (const std::size_t i : decimate(table, c.t, rate)) {
    const auto& row = table.rows[i];
    for (int j = 0; j < model.nq(); ++j) q(j) = row[static_cast<std::size_t>(c.q[static_cast<std::size_t>(j)])];
    if (!q.allFinite()) continue;  // a failed run's last row: nothing to draw
    const Eigen::Vector2d p_tip = load_point_position(model, data, ConstVectorRef<double>(q), model.load_length());
    // load_point_position ran forward_kinematics at q: joint positions and the load angle.
    json jp = json::array();
    for (int j = 0; j <= model.n(); ++j) {
      jp.push_back(round6(data.joint_position(0, j)));
      jp.push_back(round6(data.joint_position(1, j)));
    }
    json d = json::array(), a = json::array(), f = json::array();
    for (int j = 0; j < model.m(); ++j) d.push_back(round6(q(model.n() + j)));
    for (int r = 0; r < model.k(); ++r) {
      a.push_back(round6(row[static_cast<std::size_t>(c.attitude[static_cast<std::size_t>(r)])]));
      f.push_back(round6(row[static_cast<std::size_t>(c.thrust[static_cast<std::size_t>(r)])]));
    }
    t.push_back(round6(row[static_cast<std::size_t>(c.t)]));
    joints.push_back(std::move(jp));
    angle.push_back(round6(data.theta_bar_l));
    delta.push_back(std::move(d));
    att.push_back(std::move(a));
    thrust.push_back(std::move(f));
    tip.push_back({round6(p_tip.x()), round6(p_tip.y())});
  }
  return {{"t", t}, {"joints", joints}, {"angle", angle}, {"delta", delta}, {"att", att}, {"thrust", thrust}, {"tip", tip}};
}

json model_json(const MagmasModel& model) {
  json xs = json::array(), phi = json::array(), robot_x = json::array(), robot_phi = json::array(),
       links = json::array();
  auto shape = [&](double x) {
    json row = json::array();
    if (model.m() > 0) {
      const Eigen::VectorXd s = model.beam().shape_row(x);
      for (Eigen::Index i = 0; i < s.size(); ++i) row.push_back(round6(s(i)));
    }
    return row;
  };
  for (int i = 0; i < report_load_points; ++i) {
    const double x = model.load_length() * i / (report_load_points - 1);
    xs.push_back(round6(x));
    phi.push_back(shape(x));
  }
  for (int r = 0; r < model.k(); ++r) {
    const double x = model.robot_position()(r);
    robot_x.push_back(round6(x));
    robot_phi.push_back(shape(x));
  }
  return {{"n", model.n()},        {"m", model.m()},       {"k", model.k()},
          {"load_length", model.load_length()}, {"xs", xs}, {"phi", phi},
          {"phi_tip", shape(model.load_length())}, {"robot_x", robot_x}, {"robot_phi", robot_phi}};
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    if (ch == '&') out += "&amp;";
    else if (ch == '<') out += "&lt;";
    else if (ch == '>') out += "&gt;";
    else if (ch == '"') out += "&quot;";
    else out += ch;
  }
  return out;
}

/// JSON text safe inside <script>: no "</" (which could close the element).
std::string script_safe(std::string s) {
  for (std::size_t p = s.find("</"); p != std::string::npos; p = s.find("</", p + 2)) s.replace(p, 2, "<\\/");
  return s;
}

std::string& process_command_line() {
  static std::string line;
  return line;
}

}  // namespace

void set_report_command_line(const std::string& line) { process_command_line() = line; }

std::string report_version() { return std::string("magmas ") + MAGMAS_VERSION; }

void eight_shaped_reference_path(const Eigen::Vector3d& nominal_pose, double duration, double rate,
                                 std::vector<double>& t, std::vector<Eigen::Vector2d>& xy) {
  const control::EightShapedTrajectory reference(nominal_pose);
  t.clear();
  xy.clear();
  const long count = static_cast<long>(std::floor(duration * rate + 1e-9));
  for (long i = 0; i <= count; ++i) {
    const double ti = static_cast<double>(i) / rate;
    t.push_back(ti);
    xy.emplace_back(reference(ti).pose.head<2>());
  }
}

std::string report_html(const MagmasModel& model, const ReportSpec& spec) {
  if (!(spec.frame_rate > 0.0) || !(spec.plot_rate > 0.0))
    throw InputError("report: frame_rate and plot_rate must be > 0");
  json data;
  data["title"] = spec.title;
  data["study"] = spec.study;
  data["version"] = report_version();
  data["model"] = model_json(model);
  std::vector<io::NumericTable> tables;
  data["runs"] = json::array();
  for (const ReportRun& run : spec.runs) {
    tables.push_back(io::read_numeric_csv(run.log_file));
    const Columns c = find_columns(model, tables.back());
    json ref_t = json::array(), ref_xy = json::array();
    for (std::size_t i = 0; i < run.reference_t.size() && i < run.reference_xy.size(); ++i) {
      ref_t.push_back(round6(run.reference_t[i]));
      ref_xy.push_back({round6(run.reference_xy[i].x()), round6(run.reference_xy[i].y())});
    }
    json frames = frames_json(model, tables.back(), c, spec.frame_rate);
    const bool drawable = !frames["t"].empty();
    data["runs"].push_back({{"label", run.label},
                            {"group", run.group},
                            {"animate", run.animate && drawable},
                            {"log", run.log_file},
                            {"frames", std::move(frames)},
                            {"reference", {{"t", ref_t}, {"xy", ref_xy}, {"label", run.reference_label}}}});
  }
  data["plots"] = json::array();
  for (const ReportPlot& plot : spec.plots) {
    json series = json::array();
    for (const int r : plot.runs) {
      if (r < 0 || r >= static_cast<int>(tables.size()))
        throw InputError("report: plot '" + plot.title + "' names run " + std::to_string(r) + " of " +
                         std::to_string(tables.size()));
      const io::NumericTable& table = tables[static_cast<std::size_t>(r)];
      const int tc = table.column("t"), yc = table.column(plot.column);
      if (yc < 0) throw InputError(table.source + ": no column '" + plot.column + "' for plot '" + plot.title + "'");
      json x = json::array(), y = json::array();
      for (const std::size_t i : decimate(table, tc, spec.plot_rate)) {
        x.push_back(round6(table.rows[i][static_cast<std::size_t>(tc)]));
        y.push_back(round6(plot.scale * table.rows[i][static_cast<std::size_t>(yc)]));
      }
      series.push_back({{"name", spec.runs[static_cast<std::size_t>(r)].label}, {"x", x}, {"y", y}});
    }
    for (const ReportSeries& s : plot.series) {
      json x = json::array(), y = json::array();
      double next = -1e300;
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
        if (s.x[i] >= next - 1e-9 || i + 1 == s.x.size()) {
          x.push_back(round6(s.x[i]));
          y.push_back(round6(s.y[i]));
          next = s.x[i] + 1.0 / spec.plot_rate;
        }
      series.push_back({{"name", s.name}, {"x", x}, {"y", y}});
    }
    data["plots"].push_back({{"title", plot.title}, {"xlabel", plot.xlabel}, {"ylabel", plot.ylabel}, {"series", series}});
  }
  data["markdown"] = json::array();
  for (const auto& [title, text] : spec.markdown) data["markdown"].push_back({{"title", title}, {"text", text}});
  data["json"] = json::array();
  for (const auto& [title, text] : spec.json) data["json"].push_back({{"title", title}, {"text", text}});
  json files = json::array();
  for (const auto& [title, text] : spec.inputs.files) files.push_back({{"title", title}, {"text", text}});
  data["inputs"] = {{"command_line", spec.inputs.command_line.empty() ? process_command_line() : spec.inputs.command_line},
                    {"files", files}};

  // Appended piecewise: "literal" + std::string trips gcc 12's -Wrestrict false positive.
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>";
  html.append(html_escape(spec.title)).append("</title>\n<style>\n").append(joined(report_assets::kStyle));
  html.append("</style>\n</head>\n<body>\n<div id=\"app\"></div>\n<pre id=\"magmas-state\"></pre>\n");
  html.append("<script type=\"application/json\" id=\"magmas-data\">").append(script_safe(data.dump()));
  html.append("</script>\n<script>\n").append(joined(report_assets::kScript)).append("</script>\n</body>\n</html>\n");
  return html;
}

void write_report(const std::string& path, const MagmasModel& model, const ReportSpec& spec) {
  write_file_atomic(path, report_html(model, spec));
}

}  // namespace magmas::studies
