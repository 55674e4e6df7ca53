// After the tests of this process: removes what they left under the temp folder by
// testing::test_path (named with this process's id), whatever became of the tests.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace {

class RemoveTestFiles : public ::testing::Environment {
 public:
  void TearDown() override {
    namespace fs = std::filesystem;
    std::string mine = std::to_string(::getpid());
    mine.insert(mine.begin(), '-');  // ("-" + ... draws a false -Wrestrict warning from GCC 12)
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
      const std::string name = e.path().filename().string();
      const auto at = name.find(mine);
      const bool ends_there = at != std::string::npos && (at + mine.size() == name.size() || name[at + mine.size()] == '.');
      if (name.rfind("centridem-test-", 0) == 0 && ends_there) fs::remove_all(e.path(), ec);
    }
  }
};

[[maybe_unused]] ::testing::Environment* const environment = ::testing::AddGlobalTestEnvironment(new RemoveTestFiles);

}  // namespace
