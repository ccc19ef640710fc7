#pragma once
/// \file design_test_support.hpp
/// Shared by the design tests: the paper's load and an InputError check.
#include <gtest/gtest.h>

#include <string>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/core/error.hpp"

namespace magmas::design_test {

/// The paper's load (experiments/configs/paper.yaml): L = 2.5 m, EI = 51.3 N m^2, rhoA = 0.205 kg/m.
inline const BeamProperties kPaperLoad{2.5, 51.3, 0.205};

/// f() must throw InputError whose message contains `needle`.
template <typename F>
void expect_input_error(const F& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected one mentioning '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace magmas::design_test
