// The include check of docs/architecture.md (layer_check.hpp): first on small trees whose
// violations are known, then on the project itself.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "architecture/layer_check.hpp"

namespace {
namespace fs = std::filesystem;
using magmas::test::check_layers;
using magmas::test::LayerGraph;

const char* kGraph =
    "text before\n"
    "```layers\n"
    "# a comment\n"
    "core: | lib/include/magmas/core/ lib/src/core/\n"
    "model: core | lib/include/magmas/model/ lib/src/model/\n"
    "sim: model | lib/include/magmas/sim/\n"
    "```\n"
    "```layers-not\nx: | y/\n```\n";

class TinyTree : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("magmas_layers_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  void write(const std::string& rel, const std::string& text) {
    fs::create_directories((root_ / rel).parent_path());
    std::ofstream(root_ / rel) << text;
  }
  fs::path root_;
};

TEST(LayerGraph, ParsesTheBlockAndClosesTransitively) {
  const auto g = LayerGraph::parse(kGraph);
  ASSERT_EQ(g.layers.size(), 3u);
  EXPECT_EQ(g.allowed.at("sim"), (std::set<std::string>{"sim", "model", "core"}));
  EXPECT_EQ(g.allowed.at("core"), (std::set<std::string>{"core"}));
  EXPECT_EQ(g.layer_of("lib/include/magmas/model/x.hpp"), "model");
  EXPECT_EQ(g.layer_of("lib/src/core/y.cpp"), "core");
  EXPECT_EQ(g.layer_of("ocp/src/z.cpp"), "");
}

TEST(LayerGraph, RejectsCyclesUnknownLayersAndMalformedLines) {
  EXPECT_THROW(LayerGraph::parse("```layers\na: b | a/\nb: a | b/\n```\n"), std::runtime_error);
  EXPECT_THROW(LayerGraph::parse("```layers\na: nope | a/\n```\n"), std::runtime_error);
  EXPECT_THROW(LayerGraph::parse("```layers\na b\n```\n"), std::runtime_error);
  EXPECT_THROW(LayerGraph::parse("```layers\na: |\n```\n"), std::runtime_error);
  EXPECT_THROW(LayerGraph::parse("no block here"), std::runtime_error);
}

TEST_F(TinyTree, AcceptsDownwardArrowsAndReportsEachWrongOne) {
  write("lib/include/magmas/core/error.hpp", "#pragma once\n#include <string>\n");
  write("lib/include/magmas/model/model.hpp", "#pragma once\n#include \"magmas/core/error.hpp\"\n");
  write("lib/include/magmas/sim/sim.hpp", "#include \"magmas/model/model.hpp\"\n#include \"magmas/core/error.hpp\"\n");
  write("lib/src/model/model.cpp", "#include \"magmas/model/model.hpp\"\n#include \"detail.hpp\"\n");
  write("lib/src/model/detail.hpp", "#include \"magmas/core/error.hpp\"\n");
  const auto g = LayerGraph::parse(kGraph);
  EXPECT_TRUE(check_layers(root_, g, {"lib"}).empty());

  // core reaching up into model: the arrow the check exists for.
  write("lib/src/core/bad.cpp", "#include <vector>\n\n  #include \"magmas/model/model.hpp\"\n");
  auto v = check_layers(root_, g, {"lib"});
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].file, "lib/src/core/bad.cpp");
  EXPECT_EQ(v[0].line, 3);
  EXPECT_EQ(v[0].include, "magmas/model/model.hpp");
  EXPECT_NE(v[0].what.find("core -> model"), std::string::npos) << v[0].what;

  // model reaching up into sim, a header nobody has, and a file outside every layer.
  write("lib/include/magmas/model/up.hpp", "#include \"magmas/sim/sim.hpp\"\n#include \"magmas/core/gone.hpp\"\n");
  write("lib/other/stray.cpp", "int x;\n");
  v = check_layers(root_, g, {"lib"});
  ASSERT_EQ(v.size(), 4u);
  std::ostringstream all;
  for (const auto& e : v) all << e.file << ':' << e.line << ' ' << e.what << '\n';
  EXPECT_NE(all.str().find("model -> sim"), std::string::npos) << all.str();
  EXPECT_NE(all.str().find("resolves to no file"), std::string::npos) << all.str();
  EXPECT_NE(all.str().find("lib/other/stray.cpp:0 belongs to no layer"), std::string::npos) << all.str();
}

// The project's own tree against its own docs/architecture.md.
TEST(ProjectLayers, EveryIncludeFollowsAnArrowOfDocsArchitecture) {
  const fs::path root = MAGMAS_SOURCE_DIR;
  std::ifstream in(root / "docs/architecture.md");
  ASSERT_TRUE(in) << "docs/architecture.md is missing";
  std::stringstream text;
  text << in.rdbuf();
  const auto g = LayerGraph::parse(text.str());
  const auto v = check_layers(root, g, {"lib", "ocp", "identification", "experiments", "python"});
  std::ostringstream report;
  for (const auto& e : v) report << e.file << ':' << e.line << ": #include \"" << e.include << "\" " << e.what << '\n';
  EXPECT_TRUE(v.empty()) << v.size() << " wrong arrows:\n" << report.str();
}

}  // namespace
