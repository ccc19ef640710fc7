// The libFuzzer entry point of one target: MAGMAS_FUZZ_TARGET is its function in
// fuzz_targets.hpp (tests/fuzz/CMakeLists.txt builds one executable per target).
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return magmas::fuzz::MAGMAS_FUZZ_TARGET(data, size);
}
