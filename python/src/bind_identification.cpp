// Bindings: see py_common.hpp (bind_identification).
#include "py_common.hpp"

namespace magmas::python {

void bind_identification(py::module_& m) { (void)m; }

}  // namespace magmas::python
