#include "py_common.hpp"
namespace magmas::python {
void bind_simulation(py::module_& m) { (void)m; }
}
