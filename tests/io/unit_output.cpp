// Output safety (used by every run): atomic whole-file writes, row-flushed CSV,
// the run-directory rule, exact number formatting.
#include "core/Error.hpp"
#include "io/Output.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

namespace fibershear {
namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
    std::ifstream in(path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

class Output : public ::testing::Test {
  protected:
    void SetUp() override {
        m_dir = fs::temp_directory_path() /
                ("fibershear_output_" + std::to_string(::getpid()) + "_" +
                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
    }
    void TearDown() override { fs::remove_all(m_dir); }
    fs::path m_dir;
};

TEST_F(Output, AtomicWriteReplacesTheWholeFileAndLeavesNoTemporary) {
    const fs::path file = m_dir / "a.txt";
    write_file_atomic(file, "first version, longer than the second\n");
    write_file_atomic(file, "second\n");
    EXPECT_EQ(read_file(file), "second\n");
    for (const auto& e : fs::directory_iterator(m_dir)) {
        EXPECT_EQ(e.path().filename(), "a.txt");
    }
    EXPECT_THROW(write_file_atomic(m_dir / "missing" / "b.txt", "x"), IoError);
}

TEST_F(Output, RunDirectoryRule) {
    EXPECT_NO_THROW(check_run_directory(m_dir / "new", false));
    EXPECT_FALSE(fs::exists(m_dir / "new")); // checking touches nothing
    create_run_directory(m_dir / "new" / "nested", false);
    EXPECT_TRUE(fs::is_directory(m_dir / "new" / "nested"));
    EXPECT_NO_THROW(check_run_directory(m_dir / "new" / "nested", false)); // empty is fine
    write_file_atomic(m_dir / "new" / "nested" / "x", "x");
    EXPECT_THROW(check_run_directory(m_dir / "new" / "nested", false), InputError);
    EXPECT_NO_THROW(check_run_directory(m_dir / "new" / "nested", true));
    EXPECT_THROW(check_run_directory(m_dir / "new" / "nested" / "x", true), InputError);
}

TEST_F(Output, CsvRowsAreOnDiskAsSoonAsWritten) {
    const fs::path file = m_dir / "t.csv";
    CsvWriter csv(file, {"a", "b", "c"});
    EXPECT_EQ(read_file(file), "a,b,c\n");
    csv.write_row({1.5, std::nullopt, -2.0});
    EXPECT_EQ(read_file(file), "a,b,c\n1.5,,-2\n"); // readable while the writer is open
    EXPECT_THROW(csv.write_row({1.0}), IoError);
}

TEST_F(Output, NumbersRoundTripExactly) {
    for (const double v : {0.1, 1.0 / 3.0, 2.0 / 7.0, 1e-300, -123456.789e10}) {
        EXPECT_EQ(std::stod(format_number(v)), v) << format_number(v);
    }
    EXPECT_EQ(format_number(0.1), "0.1"); // shortest form, not 0.10000000000000001
    EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
}

TEST_F(Output, JsonAndLog) {
    write_json_atomic(m_dir / "s.json", {{"x", 1}});
    EXPECT_EQ(read_file(m_dir / "s.json"), "{\n  \"x\": 1\n}\n");
    LogFile log(m_dir / "log.txt");
    log.line("hello");
    log.warning("careful");
    const std::string text = read_file(m_dir / "log.txt");
    EXPECT_NE(text.find("Z hello\n"), std::string::npos) << text;
    EXPECT_NE(text.find("Z warning: careful\n"), std::string::npos) << text;
}

} // namespace
} // namespace fibershear
