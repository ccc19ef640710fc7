#pragma once
/// \file cli_temp.hpp
/// The temporary directory of the test_cli_pipeline tests (one per process), removed at the
/// end when every test passed (kept for inspection otherwise).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

namespace magmas::test {

inline std::filesystem::path cli_temp_root() {
  return std::filesystem::temp_directory_path() / ("magmas_cli_pipeline_" + std::to_string(::getpid()));
}

/// A fresh (emptied) directory `name` below cli_temp_root(), not created.
inline std::string fresh_cli_dir(const std::string& name) {
  const auto dir = cli_temp_root() / name;
  std::filesystem::remove_all(dir);
  return dir.string();
}

class CliTempCleanUp : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!::testing::UnitTest::GetInstance()->Failed()) std::filesystem::remove_all(cli_temp_root());
  }
};

}  // namespace magmas::test
