// write_text_atomically: the file holds the old text or the new, never a part; failures name the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "vantage/core/files.hpp"

namespace vantage {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("vantage_files_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(Files, AtomicWriteReplacesTheFileAndLeavesNoTemporary) {
  const fs::path dir = fresh_dir("replace");
  const fs::path file = dir / "sub" / "run.json";  // the parent is created
  ASSERT_TRUE(write_text_atomically(file, "{\"views\": 1}\n"));
  EXPECT_EQ(read(file), "{\"views\": 1}\n");
  ASSERT_TRUE(write_text_atomically(file, "{\"views\": 2}\n"));
  EXPECT_EQ(read(file), "{\"views\": 2}\n");
  EXPECT_FALSE(fs::exists(dir / "sub" / "run.json.tmp"));
  fs::remove_all(dir);
}

TEST(Files, AFailedWriteNamesThePathAndKeepsTheOldFile) {
  const fs::path dir = fresh_dir("fail");
  fs::create_directories(dir);
  std::ofstream(dir / "file") << "keep me\n";
  // A parent that is a file: neither the folder nor the temporary can be made.
  const auto bad = write_text_atomically(dir / "file" / "run.json", "x");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kIoError);
  EXPECT_NE(bad.error().message.find((dir / "file").string()), std::string::npos) << bad.error().message;
  // A target that is a folder: the temporary is written, the rename refused, the folder kept.
  fs::create_directories(dir / "folder");
  const auto onto_folder = write_text_atomically(dir / "folder", "x");
  ASSERT_FALSE(onto_folder);
  EXPECT_NE(onto_folder.error().message.find("cannot be replaced"), std::string::npos) << onto_folder.error().message;
  EXPECT_TRUE(fs::is_directory(dir / "folder"));
  EXPECT_EQ(read(dir / "file"), "keep me\n");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vantage
