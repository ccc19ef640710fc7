// The extension module magmas._magmas: the exception translation, the helpers of py_common.hpp,
// and the registration of every binding file. The package python/magmas/__init__.py re-exports it.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <regex>
#include <sstream>

#include "magmas/core/error.hpp"
#include "py_common.hpp"

namespace magmas::python {

System System::make(io::SystemFile f, std::string source) {
  System s;
  auto file = std::make_shared<io::SystemFile>(std::move(f));
  s.model = std::make_shared<const MagmasModel>(MagmasModel::build(file->system));
  s.workspace = std::make_shared<MagmasData<double>>(*s.model);
  s.file = std::move(file);
  s.source = std::move(source);
  return s;
}

void check_vector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index size, const std::string& name,
                  const std::string& what) {
  if (v.size() != size)
    throw InputError(name + ": expected " + std::to_string(size) + " values (" + what + "), got " +
                     std::to_string(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v(i)))
      throw InputError(name + "[" + std::to_string(i) + "]: expected a finite number, got " + std::to_string(v(i)));
}

namespace {

YAML::Node to_yaml(const py::handle& h, const std::string& path) {
  if (h.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::bool_>(h)) return YAML::Node(h.cast<bool>());
  if (py::isinstance<py::str>(h)) return YAML::Node(h.cast<std::string>());
  if (py::isinstance<py::int_>(h)) return YAML::Node(h.cast<long long>());
  if (py::isinstance<py::float_>(h)) return YAML::Node(h.cast<double>());
  if (py::isinstance<py::dict>(h)) {
    YAML::Node node(YAML::NodeType::Map);
    for (const auto& [key, value] : h.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key))
        throw InputError("key `" + path + "`: keys must be strings, found " + py::repr(key).cast<std::string>());
      const std::string k = key.cast<std::string>();
      node[k] = to_yaml(value, path.empty() ? k : path + "." + k);
    }
    return node;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    YAML::Node node(YAML::NodeType::Sequence);
    std::size_t i = 0;
    for (const auto& e : h) node.push_back(to_yaml(e, path + "[" + std::to_string(i++) + "]"));
    return node;
  }
  // numpy scalars and arrays: through their Python equivalents.
  if (py::hasattr(h, "tolist") && py::hasattr(h, "dtype")) return to_yaml(h.attr("tolist")(), path);
  throw InputError("key `" + path + "`: expected a number, string, bool, None, list or dict, found " +
                   py::repr(h).cast<std::string>());
}

}  // namespace

std::string python_to_yaml(const py::handle& tree, const std::string& what) {
  if (!py::isinstance<py::dict>(tree))
    throw InputError(what + ": expected a dict, found " + py::repr(tree).cast<std::string>());
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out.SetSeqFormat(YAML::Flow);
  out << to_yaml(tree, "");
  return out.c_str();
}

std::string dict_message(const std::string& message, const std::string& source) {
  // "<dict>:12: key `load.EI`: ..." -> "key `load.EI`: ..."
  const std::regex prefix(std::regex_replace(source, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") + R"(:\d+: )");
  return std::regex_replace(message, prefix, "");
}

py::object json_to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(json_to_python(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = json_to_python(v);
      return d;
    }
    default: return py::none();
  }
}

}  // namespace magmas::python

PYBIND11_MODULE(_magmas, m) {
  namespace mp = magmas::python;
  namespace py = pybind11;
  m.doc() = "magmas: optimal control of aerial-ground co-manipulation of flexible loads (C++ extension).";
  m.attr("__version__") = MAGMAS_VERSION;
  m.attr("_source_dir") = MAGMAS_SOURCE_DIR;  // experiments/ of the tree it was built from
  m.attr("_share_dir") = MAGMAS_SHARE_DIR;    // configs/, tasks/ once installed
  static py::exception<magmas::NumericalError> numerical_error(m, "NumericalError", PyExc_RuntimeError);
  numerical_error.doc() = "A numerical precondition failed (a singular Jacobian, a matrix that must be positive definite).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const magmas::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const magmas::NumericalError& e) {
      numerical_error(e.what());
    }
  });
  mp::bind_system(m);
  mp::bind_simulation(m);
  mp::bind_control(m);
  mp::bind_identification(m);
  mp::bind_design(m);
  mp::bind_ocp(m);
  mp::bind_sweep(m);
}
