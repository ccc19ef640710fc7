#include "py_common.hpp"
namespace magmas::python {
void bind_control(py::module_& m) { (void)m; }
}
