// magmas.sweep: a robustness campaign (experiments/studies/sweep.hpp), serially in this
// process; the same spec, records and summary as `magmas sweep` (which also runs under mpirun).
#include <nlohmann/json.hpp>
#include <string>

#include "py_common.hpp"
#include "studies/sweep.hpp"

namespace magmas::python {

void bind_sweep(py::module_& m) {
  m.def(
      "sweep",
      [](const std::string& spec_path, const std::string& out, bool figures, py::object progress) {
        const studies::SweepSpec spec = studies::load_sweep_spec(spec_path);
        studies::SweepRunOptions o;
        o.out_dir = out;
        o.figures = figures;
        if (!progress.is_none())
          o.progress = [progress](const std::string& line) {
            py::gil_scoped_acquire gil;
            progress(line);
          };
        studies::SweepReport rep;
        {
          py::gil_scoped_release release;  // the runs are C++; a progress callback takes the GIL back
          rep = studies::run_sweep(spec, o);
        }
        nlohmann::json j = nlohmann::json::parse(studies::sweep_summary_json(spec, rep.summary));
        j["run"] = {{"tasks", rep.tasks}, {"skipped", rep.skipped}, {"ran", rep.ran},
                    {"wall_time", rep.wall_time}, {"dropped_torn_records", rep.dropped_torn}, {"files", rep.files}};
        nlohmann::json records = nlohmann::json::array();
        for (const auto& line : studies::read_sweep_records(out)) records.push_back(nlohmann::json::parse(line));
        j["records"] = records;
        return json_to_python(j);
      },
      py::arg("spec"), py::arg("out"), py::arg("figures") = false, py::arg("progress") = py::none(),
      R"doc(Runs the robustness sweep of the spec file `spec` (YAML, schema: README "Robustness sweeps")
into the folder `out`, serially, and returns a dict: the summary (the keys of summary.json: "groups"
with per scenario and controller the runs, failures, failure_rate {value, ci95} and metrics
{median, p90, mean: {value, ci95}, worst, worst_case}, in SI units; "paired" differences), "run"
(tasks, skipped, ran, wall_time s, files) and "records" (one dict per (case, scenario, controller)).

Resumable like the CLI: the same spec into the same `out` skips what is done; another spec raises
ValueError. `progress`: None or a callable taking one line of text. For MPI across ranks, run the
CLI: `mpirun -np K magmas sweep --spec SPEC --out DIR`.)doc");
}

}  // namespace magmas::python
