#include "fuzz_targets.hpp"

#include <cstdlib>
#include <iostream>

#include "magmas/core/error.hpp"
#include "magmas/io/load_file.hpp"
#include "magmas/io/record_file.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "studies/sweep.hpp"

namespace magmas::fuzz {

namespace {

/// Runs `read` on the input as text; an InputError is the expected answer to bad input.
template <typename Read>
int guarded(const std::uint8_t* data, std::size_t size, Read&& read) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    read(text);
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace

int system_file(const std::uint8_t* data, std::size_t size) {
  return guarded(data, size, [](const std::string& text) {
    const io::SystemFile f = io::parse_system_file(text, "fuzz.yaml");
    const std::string written = io::system_file_text(f);
    if (io::system_file_text(io::parse_system_file(written, "written.yaml")) != written) {
      std::cerr << "system file: written text does not read back to itself:\n" << written;
      std::abort();
    }
  });
}

int load_file(const std::uint8_t* data, std::size_t size) {
  return guarded(data, size, [](const std::string& text) { (void)io::parse_load_file(text, "fuzz.yaml"); });
}

int task_file(const std::uint8_t* data, std::size_t size) {
  static const SystemConfig paper = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  return guarded(data, size, [](const std::string& text) { (void)io::parse_task(text, paper, "fuzz.yaml"); });
}

int vibration_record(const std::uint8_t* data, std::size_t size) {
  return guarded(data, size, [](const std::string& text) { (void)io::parse_vibration_csv(text, "fuzz.csv"); });
}

int sweep_spec(const std::uint8_t* data, std::size_t size) {
  return guarded(data, size, [](const std::string& text) {
    (void)studies::parse_sweep_spec(text, "fuzz.yaml", std::string(MAGMAS_SOURCE_DIR) + "/experiments/sweeps");
  });
}

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {{"system_file", system_file},
                                        {"load_file", load_file},
                                        {"task_file", task_file},
                                        {"vibration_record", vibration_record},
                                        {"sweep_spec", sweep_spec}};
  return t;
}

}  // namespace magmas::fuzz
