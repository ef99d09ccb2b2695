#include "io/Hdf5File.hpp"

#include "core/Error.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

/// A fresh empty directory per test, removed at the end.
class Hdf5FileTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() /
                ("fibershear_hdf5_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
    }
    void TearDown() override { fs::remove_all(m_dir); }
    fs::path m_dir;
};

std::string io_error_of(const std::function<void()>& action) {
    try {
        action();
    } catch (const IoError& e) {
        return e.what();
    }
    return "";
}

void write_sample(const fs::path& path) {
    Hdf5File file = Hdf5File::create(path);
    const std::vector<double> doubles{1.0, -2.5, 1e-300, std::numeric_limits<double>::max()};
    const std::vector<std::int64_t> ints{std::numeric_limits<std::int64_t>::min(), -1, 0,
                                         std::numeric_limits<std::int64_t>::max()};
    const std::vector<std::uint64_t> uints{0, 42, std::numeric_limits<std::uint64_t>::max()};
    file.write("doubles", doubles);
    file.write("fluid/state/ints", ints);
    file.create_group("fibers");
    file.write("fibers/uints", uints);
    const std::vector<double> cube{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
    const std::vector<std::size_t> dims{2, 3, 2};
    file.write("fluid/cube", cube, dims);
    file.write("empty", std::vector<double>{});
    file.write_attribute("/", "format", std::string("fibershear checkpoint"));
    file.write_attribute("/", "version", std::int64_t{3});
    file.write_attribute("fibers", "note", std::string(""));
    file.write_attribute("fluid/cube", "step", std::int64_t{-7});
    file.write_attribute("fluid", "strain", 0.1 + 0.2);
    file.commit();
}

} // namespace

TEST_F(Hdf5FileTest, RoundTripOfEveryTypeBitForBit) {
    const fs::path path = m_dir / "sample.h5";
    write_sample(path);
    const Hdf5File file = Hdf5File::open_read(path);
    const std::vector<double> doubles = file.read_double("doubles");
    ASSERT_EQ(doubles.size(), 4u);
    EXPECT_EQ(doubles[1], -2.5);
    EXPECT_EQ(doubles[2], 1e-300);
    EXPECT_EQ(doubles[3], std::numeric_limits<double>::max());
    const std::vector<std::int64_t> ints = file.read_int64("fluid/state/ints");
    EXPECT_EQ(ints.front(), std::numeric_limits<std::int64_t>::min());
    EXPECT_EQ(ints.back(), std::numeric_limits<std::int64_t>::max());
    EXPECT_EQ(file.read_uint64("fibers/uints").back(), std::numeric_limits<std::uint64_t>::max());
    EXPECT_EQ(file.dimensions("fluid/cube"), (std::vector<std::size_t>{2, 3, 2}));
    EXPECT_EQ(file.read_double("fluid/cube")[7], 7.0);
    EXPECT_TRUE(file.read_double("empty").empty());
    EXPECT_EQ(file.read_string_attribute("/", "format"), "fibershear checkpoint");
    EXPECT_EQ(file.read_int_attribute("/", "version"), 3);
    EXPECT_EQ(file.read_string_attribute("fibers", "note"), "");
    EXPECT_EQ(file.read_int_attribute("fluid/cube", "step"), -7);
    EXPECT_EQ(file.read_double_attribute("fluid", "strain"), 0.1 + 0.2);
    EXPECT_TRUE(file.exists("fluid/state/ints"));
    EXPECT_TRUE(file.exists("/fibers"));
    EXPECT_FALSE(file.exists("fluid/nothing/here"));
    EXPECT_FALSE(file.writable());
}

TEST_F(Hdf5FileTest, AtomicCreationShowsNothingUntilCommit) {
    const fs::path path = m_dir / "checkpoint.h5";
    {
        Hdf5File file = Hdf5File::create(path);
        file.write("x", std::vector<double>{1.0});
        EXPECT_FALSE(fs::exists(path));
        EXPECT_TRUE(fs::exists(m_dir / "checkpoint.h5.tmp"));
        file.commit();
    }
    EXPECT_TRUE(fs::exists(path));
    EXPECT_FALSE(fs::exists(m_dir / "checkpoint.h5.tmp"));
    // A second file abandoned before commit (an exception mid-write) leaves the first intact.
    {
        Hdf5File file = Hdf5File::create(path);
        file.write("x", std::vector<double>{2.0});
    }
    EXPECT_FALSE(fs::exists(m_dir / "checkpoint.h5.tmp"));
    EXPECT_EQ(Hdf5File::open_read(path).read_double("x")[0], 1.0);
    // A committed one replaces it.
    {
        Hdf5File file = Hdf5File::create(path);
        file.write("x", std::vector<double>{3.0});
        file.commit();
    }
    EXPECT_EQ(Hdf5File::open_read(path).read_double("x")[0], 3.0);
}

TEST_F(Hdf5FileTest, MissingFileIsAnIoErrorNamingThePath) {
    const fs::path path = m_dir / "absent.h5";
    const std::string msg = io_error_of([&] { Hdf5File::open_read(path); });
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
}

TEST_F(Hdf5FileTest, TruncatedFileIsAnIoError) {
    const fs::path path = m_dir / "damaged.h5";
    {
        Hdf5File file = Hdf5File::create(path);
        file.write("big", std::vector<double>(20000, 1.5));
        file.commit();
    }
    // Cut off the second half (the end of the data and the file's end-of-file record).
    fs::resize_file(path, fs::file_size(path) / 2);
    const std::string msg = io_error_of([&] {
        const Hdf5File file = Hdf5File::open_read(path);
        file.read_double("big");
    });
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    // Garbage that is not HDF5 at all.
    std::ofstream(m_dir / "garbage.h5") << "not an HDF5 file";
    EXPECT_NE(io_error_of([&] { Hdf5File::open_read(m_dir / "garbage.h5"); }), "");
}

TEST_F(Hdf5FileTest, MissingDatasetOrAttributeOrWrongTypeIsAnIoError) {
    const fs::path path = m_dir / "sample.h5";
    write_sample(path);
    const Hdf5File file = Hdf5File::open_read(path);
    std::string msg = io_error_of([&] { file.read_double("fluid/u"); });
    EXPECT_NE(msg.find("fluid/u"), std::string::npos) << msg;
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    msg = io_error_of([&] { file.read_int64("doubles"); });
    EXPECT_NE(msg.find("another type"), std::string::npos) << msg;
    EXPECT_NE(io_error_of([&] { file.read_double("fibers/uints"); }), "");
    EXPECT_NE(io_error_of([&] { file.read_uint64("fluid/state/ints"); }), "");
    msg = io_error_of([&] { file.read_int_attribute("/", "versoin"); });
    EXPECT_NE(msg.find("versoin"), std::string::npos) << msg;
    EXPECT_NE(io_error_of([&] { file.read_int_attribute("/", "format"); }), "");
    EXPECT_NE(io_error_of([&] { file.read_double_attribute("/", "version"); }), "");
    EXPECT_NE(io_error_of([&] { file.read_string_attribute("nowhere", "format"); }), "");
}

TEST_F(Hdf5FileTest, UnwritablePlacesAndMisuseAreIoErrors) {
    const fs::path path = m_dir / "no" / "such" / "dir" / "file.h5";
    const std::string msg = io_error_of([&] { Hdf5File::create(path); });
    EXPECT_NE(msg.find("file.h5.tmp"), std::string::npos) << msg;
    write_sample(m_dir / "sample.h5");
    Hdf5File reader = Hdf5File::open_read(m_dir / "sample.h5");
    EXPECT_NE(io_error_of([&] { reader.write("x", std::vector<double>{1.0}); }), "");
    EXPECT_NE(io_error_of([&] { reader.commit(); }), "");
    Hdf5File writer = Hdf5File::create(m_dir / "other.h5");
    writer.write("x", std::vector<double>{1.0});
    EXPECT_NE(io_error_of([&] { writer.write("x", std::vector<double>{2.0}); }), "");
    const std::vector<std::size_t> dims{2, 2};
    EXPECT_NE(io_error_of([&] { writer.write("y", std::vector<double>{1.0, 2.0}, dims); }), "");
    // Moved-from objects are closed and harmless.
    Hdf5File moved = std::move(writer);
    moved.commit();
    EXPECT_TRUE(fs::exists(m_dir / "other.h5"));
}
