#pragma once
/// \file io_test_support.hpp
/// Helpers of the io tests: edit a YAML text, catch the InputError of a reader.
#include <gtest/gtest.h>

#include <string>

#include "magmas/core/error.hpp"

namespace magmas::test {

/// `text` with the first `from` replaced by `to` (a test bug, reported, if `from` is absent).
inline std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  EXPECT_NE(p, std::string::npos) << "test bug: '" << from << "' not in the text";
  if (p != std::string::npos) text.replace(p, from.size(), to);
  return text;
}

/// The message of the InputError that `read()` throws (fails the test if none is thrown;
/// `what` names the input in that failure).
template <typename Read>
std::string input_error_of(Read&& read, const std::string& what) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << what;
  return "";
}

}  // namespace magmas::test
