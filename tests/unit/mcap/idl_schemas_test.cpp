// vantage::idl::schema_idl(): one self-contained IDL text per type, dependencies first, without
// preprocessor lines. (That Foxglove's parser decodes every type from them is the reference check,
// tests/mcap_reference.)
#include <gtest/gtest.h>

#include <algorithm>

#include "vantage/idl/schemas.hpp"

namespace vantage::idl {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(IdlSchemas, EveryTypeOfEveryFileIsFound) {
  const auto names = type_names();
  // As many as the files define (one "struct X {" or "enum X {" per type), each text defining it once.
  // Counted line by line: a line that, after any annotations (@final, @appendable), starts a
  // struct, enum or union definition.
  std::size_t declared = 0;
  for (const auto& f : idl_files()) {
    const std::string text(f.text);
    for (std::size_t p = 0; p < text.size();) {
      const std::size_t end = std::min(text.find('\n', p), text.size());
      std::string line = text.substr(p, end - p);
      p = end + 1;
      while (line.starts_with("@")) line = line.substr(std::min(line.find(' '), line.size() - 1) + 1);
      for (const char* kind : {"struct ", "enum ", "union "}) {
        declared += line.starts_with(kind) && line.find('{') != std::string::npos;
      }
    }
  }
  EXPECT_GE(declared, 36u);
  EXPECT_EQ(names.size(), declared);
  for (const char* t : {"vantage::msg::Header", "vantage::msg::RangeImage", "vantage::msg::MapDelta",
                        "vantage::msg::ServiceStatus", "vantage::msg::PlanResult", "vantage::msg::ViewCandidates",
                        "vantage::msg::ModelUpdate", "vantage::msg::JointTrajectory", "vantage::msg::AngularModel"}) {
    EXPECT_TRUE(std::find(names.begin(), names.end(), t) != names.end()) << t;
  }
  for (const auto& name : names) {
    const std::string text = schema_idl(name);
    ASSERT_FALSE(text.empty()) << name;
    const std::string leaf = name.substr(name.rfind(':') + 1);
    EXPECT_EQ(count(text, "struct " + leaf + " {") + count(text, "enum " + leaf + " {"), 1u) << name;
    // No preprocessor line survives: the parser has no preprocessor.
    for (std::size_t p = 0; p < text.size();) {
      const std::size_t end = std::min(text.find('\n', p), text.size());
      const std::string line = text.substr(p, end - p);
      EXPECT_NE(line.find_first_not_of(" \t") == std::string::npos ? ' ' : line[line.find_first_not_of(" \t")], '#')
          << name << ": " << line;
      p = end + 1;
    }
  }
}

TEST(IdlSchemas, DependenciesComeFirstAndOnce) {
  const std::string motion = schema_idl("vantage::msg::PlanRequest");
  // motion.idl includes common.idl and arm.idl, which includes common.idl again.
  EXPECT_EQ(count(motion, "// ---- common.idl ----"), 1u);
  EXPECT_EQ(count(motion, "struct Header {"), 1u);
  const auto common = motion.find("struct Header {");
  const auto arm = motion.find("struct JointState {");
  const auto plan = motion.find("struct PlanRequest {");
  ASSERT_NE(arm, std::string::npos);
  EXPECT_LT(common, arm);
  EXPECT_LT(arm, plan);
  // A type's text holds its own file and what it includes, nothing else.
  const std::string range = schema_idl("vantage::msg::RangeImage");
  EXPECT_NE(range.find("struct Pose {"), std::string::npos);
  EXPECT_EQ(range.find("struct MapDelta {"), std::string::npos);
  EXPECT_NE(range.find("sequence<float, kMaxRangePixels> ranges_m;"), std::string::npos);
}

TEST(IdlSchemas, UnknownTypesAreNamed) {
  EXPECT_TRUE(schema_idl("vantage::msg::NoSuchType").empty());
  EXPECT_TRUE(schema_idl("RangeImage").empty());  // names are fully qualified
  auto e = find_schema_idl("vantage::msg::NoSuchType");
  ASSERT_FALSE(e.has_value());
  EXPECT_EQ(e.error().code, ErrorCode::kNotFound);
  EXPECT_NE(e.error().message.find("vantage::msg::NoSuchType"), std::string::npos);
}

TEST(IdlSchemas, TheEmbeddedFilesAreTheIdlFolder) {
  const auto files = idl_files();
  EXPECT_EQ(files.size(), 8u);
  for (const auto& f : files) {
    EXPECT_TRUE(f.name.ends_with(".idl"));
    EXPECT_NE(f.text.find("module vantage"), std::string_view::npos) << f.name;
  }
}

}  // namespace
}  // namespace vantage::idl
