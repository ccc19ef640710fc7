// Bindings: see py_common.hpp (bind_design).
#include "py_common.hpp"

namespace magmas::python {

void bind_design(py::module_& m) { (void)m; }

}  // namespace magmas::python
