#pragma once
/// \file error.hpp
/// Error types of magmas. Misuse and bad input throw; numerical failure of a
/// solver is returned as a status in its result struct (see each solver).
#include <optional>
#include <stdexcept>
#include <string>

namespace magmas {

/// Bad user input: a configuration key, a data file, a task, a flag.
/// The message names the key path (e.g. `load.EI`) or file and line, the value
/// and what was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A precondition of a numerical routine does not hold (wrong vector size, a
/// NaN in an argument, a singular matrix where an invertible one is required).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What every options or description struct's `validate()` returns: empty when every field
/// holds, else the message naming the field (key path), its value and what is expected.
/// One convention everywhere: each default and each check lives once, in the library's
/// struct; a caller either reports the message (the CLI: exit code 2) or throws it.
using ValidationError = std::optional<std::string>;

/// Throws InputError(*error) when `error` holds a message.
inline void require_valid(const ValidationError& error) {
  if (error) throw InputError(*error);
}

}  // namespace magmas
