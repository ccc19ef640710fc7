// Bindings: see py_common.hpp (bind_ocp).
#include "py_common.hpp"

namespace magmas::python {

void bind_ocp(py::module_& m) { (void)m; }

}  // namespace magmas::python
