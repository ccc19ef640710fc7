#pragma once
/// \file fuzz_targets.hpp
/// The fuzzed readers (README.md, "Fuzzing"): one function per reader, called by the
/// libFuzzer entry point of its target (fuzz_main.cpp, built with -DMAGMAS_FUZZ=ON and clang)
/// and by fuzz_replay (a plain executable of the test suite that feeds every file of
/// tests/fuzz/corpus/<name>/ to the same function, under GCC and under ASan+UBSan).
///
/// Each function catches magmas::InputError, the readers' documented failure on bad input
/// (the CLI's exit 2), and nothing else: any other exception escapes and aborts (a finding),
/// as do sanitizer reports and leaks.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace magmas::fuzz {

/// A system file (io::parse_system_file); what it accepts must write out and read back
/// (io::system_file_text) to the same text.
int system_file(const std::uint8_t* data, std::size_t size);
/// A load file (io::parse_load_file, the --load FILE of every verb and identify's load.yaml).
int load_file(const std::uint8_t* data, std::size_t size);
/// A plan-task file (io::parse_task) on the shipped experiments/configs/paper.yaml.
int task_file(const std::uint8_t* data, std::size_t size);
/// A vibration record, CSV (io::parse_vibration_csv).
int vibration_record(const std::uint8_t* data, std::size_t size);
/// A sweep spec (studies::parse_sweep_spec), relative system paths from experiments/sweeps/.
int sweep_spec(const std::uint8_t* data, std::size_t size);

struct Target {
  std::string name;  ///< its corpus folder: tests/fuzz/corpus/<name>/
  int (*run)(const std::uint8_t*, std::size_t);
};
const std::vector<Target>& targets();

}  // namespace magmas::fuzz
