// Downstream use of magmas::core: the paper's bare load, first frequency.
#include <cmath>
#include <cstdio>

#include "magmas/beam/modal_beam.hpp"

int main() {
  const auto beam = magmas::ModalBeam::build({2.5, 51.3, 0.205}, {}, 2);
  const double f1 = beam.frequencies_hz()[0];
  std::printf("f1 = %.4f Hz\n", f1);
  return std::abs(f1 - 1.416) < 2e-3 ? 0 : 1;  // docs/paper-corrections.md C8: 1.416 Hz bare
}
