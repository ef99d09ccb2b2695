// Checkpoint container: round trip of every kind bit for bit, rotation
// keeps the newest two, a foreign format version is refused, a damaged newest checkpoint
// (truncated, or one flipped byte inside a dataset) falls back to the previous one with a
// warning, all damaged is an error, an interrupted write is ignored.
#include "io/Checkpoint.hpp"

#include "core/Error.hpp"
#include "io/Hdf5File.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

class CheckpointTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() /
                ("fibershear_ckpt_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
        fs::remove_all(m_dir);
    }
    void TearDown() override { fs::remove_all(m_dir); }
    fs::path m_dir;
};

template <class E> std::string error_of(const std::function<void()>& action) {
    try {
        action();
    } catch (const E& e) {
        return e.what();
    }
    return "";
}

/// A distinctive array: its bytes occur nowhere else in the file (checked by the caller).
std::vector<double> marker_values(std::int64_t step) {
    std::vector<double> v(64);
    for (std::size_t i = 0; i < v.size(); ++i) {
        v[i] = 1.2345678901234567e-3 * static_cast<double>(i + 1) + static_cast<double>(step);
    }
    return v;
}

/// A small checkpoint of every kind at `step`.
fs::path write_checkpoint(const fs::path& dir, std::int64_t step) {
    CheckpointWriter writer(dir, step);
    writer.put("fluid/u", marker_values(step));
    writer.put("clock/step", step);
    writer.put("rng/state", std::string("mt19937_64 state ") + std::to_string(step));
    return writer.commit();
}

std::vector<char> slurp(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spill(const fs::path& path, const std::vector<char>& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::int64_t> steps_in(const fs::path& dir) {
    std::vector<std::int64_t> steps;
    for (const CheckpointEntry& e : list_checkpoints(dir)) {
        steps.push_back(e.step);
    }
    return steps;
}

} // namespace

// Published FNV-1a 64 test vectors (Fowler, Noll, Vo; IETF draft-eastlake-fnv).
TEST(Fnv1a64, KnownVectors) {
    auto hash = [](std::string_view s) {
        return fnv1a64(std::as_bytes(std::span<const char>(s.data(), s.size())));
    };
    EXPECT_EQ(hash(""), 0xcbf29ce484222325ULL);
    EXPECT_EQ(hash("a"), 0xaf63dc4c8601ec8cULL);
    EXPECT_EQ(hash("foobar"), 0x85944171f73967e8ULL);
}

TEST_F(CheckpointTest, RoundTripEveryKindBitForBit) {
    const double nan_payload = std::bit_cast<double>(0x7ff8dead'beef0001ULL);
    const std::vector<double> doubles{0.0,
                                      -0.0,
                                      1e-310,
                                      -std::numeric_limits<double>::max(),
                                      std::numeric_limits<double>::infinity(),
                                      nan_payload,
                                      0.1 + 0.2};
    const std::vector<std::int64_t> ints{std::numeric_limits<std::int64_t>::min(), -1, 0, 7};
    const std::vector<std::uint64_t> keys{0, 1ULL << 63, std::numeric_limits<std::uint64_t>::max()};
    // Lengths 0, 7 (not a multiple of the 8-byte packing) and with NUL and non-ASCII bytes.
    const std::string text("ab\0c\xff\n\xe2\x82\xac tail", 13);
    std::string big(20000, 'x');
    for (std::size_t i = 0; i < big.size(); ++i) {
        big[i] = static_cast<char>(i * 7 % 251);
    }

    CheckpointWriter writer(m_dir, 42);
    writer.put("fluid/u", doubles);
    writer.put("contacts/history", ints);
    writer.put("contacts/keys", keys);
    writer.put("contacts/none", std::vector<std::uint64_t>{});
    writer.put("clock/strain", 0.5 + 1e-16);
    writer.put("clock/step", std::int64_t{-3});
    writer.put("rng/calls", std::uint64_t{18446744073709551615ULL});
    writer.put("rng/state", text);
    writer.put("rng/seven", std::string_view("1234567"));
    writer.put("rng/empty", std::string_view(""));
    writer.put("config/big", big);
    const fs::path path = writer.commit();
    EXPECT_EQ(path, m_dir / "checkpoint_42.h5");
    EXPECT_FALSE(fs::exists(m_dir / "checkpoint_42.h5.tmp"));

    const CheckpointReader reader(m_dir);
    EXPECT_TRUE(reader.warnings().empty());
    EXPECT_EQ(reader.step(), 42);
    EXPECT_EQ(reader.format_version(), k_checkpoint_format_version);
    EXPECT_EQ(reader.names(),
              (std::vector<std::string>{"fluid/u", "contacts/history", "contacts/keys",
                                        "contacts/none", "clock/strain", "clock/step", "rng/calls",
                                        "rng/state", "rng/seven", "rng/empty", "config/big"}));
    const std::vector<double> u = reader.get_doubles("fluid/u");
    ASSERT_EQ(u.size(), doubles.size());
    for (std::size_t i = 0; i < u.size(); ++i) {
        EXPECT_EQ(std::bit_cast<std::uint64_t>(u[i]), std::bit_cast<std::uint64_t>(doubles[i]))
            << i;
    }
    EXPECT_EQ(reader.get_int64s("contacts/history"), ints);
    EXPECT_EQ(reader.get_uint64s("contacts/keys"), keys);
    EXPECT_TRUE(reader.get_uint64s("contacts/none").empty());
    EXPECT_EQ(reader.get_double("clock/strain"), 0.5 + 1e-16);
    EXPECT_EQ(reader.get_int64("clock/step"), -3);
    EXPECT_EQ(reader.get_uint64("rng/calls"), 18446744073709551615ULL);
    EXPECT_EQ(reader.get_string("rng/state"), text);
    EXPECT_EQ(reader.get_string("rng/seven"), "1234567");
    EXPECT_EQ(reader.get_string("rng/empty"), "");
    EXPECT_EQ(reader.get_string("config/big"), big);

    std::vector<double> into(doubles.size());
    reader.read("fluid/u", into);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(into[5]), 0x7ff8dead'beef0001ULL);
    std::vector<std::uint64_t> into_keys(3);
    reader.read("contacts/keys", into_keys);
    EXPECT_EQ(into_keys, keys);

    // Mismatches are input errors that name the dataset.
    std::vector<double> wrong_size(doubles.size() + 1);
    EXPECT_NE(error_of<InputError>([&] {
                  reader.read("fluid/u", wrong_size);
              }).find("holds 7 values, this case needs 8"),
              std::string::npos);
    EXPECT_NE(error_of<InputError>([&] {
                  (void)reader.get_doubles("fluid/v");
              }).find("has no dataset 'fluid/v'"),
              std::string::npos);
    EXPECT_NE(error_of<InputError>([&] {
                  (void)reader.get_doubles("contacts/keys");
              }).find("holds uint64 values, not double"),
              std::string::npos);
    EXPECT_NE(error_of<InputError>([&] {
                  (void)reader.get_double("fluid/u");
              }).find("holds 7 values, not one"),
              std::string::npos);
    EXPECT_FALSE(reader.contains("_checkpoint/index"));
}

TEST_F(CheckpointTest, BadNamesAndMisuseAreRefused) {
    CheckpointWriter writer(m_dir, 1);
    const std::vector<double> one{1.0};
    for (const std::string name : {"", "/abs", "a//b", "end/", "new\nline", "_checkpoint/x"}) {
        EXPECT_FALSE(error_of<IoError>([&] { writer.put(name, one); }).empty()) << name;
    }
    writer.put("a", one);
    EXPECT_NE(error_of<IoError>([&] { writer.put("a", one); }).find("put twice"),
              std::string::npos);
    writer.commit();
    EXPECT_NE(error_of<IoError>([&] { writer.put("b", one); }).find("after commit"),
              std::string::npos);
    EXPECT_FALSE(error_of<IoError>([&] { writer.commit(); }).empty());
}

TEST_F(CheckpointTest, RotationKeepsTheNewestTwo) {
    for (const std::int64_t step : {100, 200, 300, 400}) {
        write_checkpoint(m_dir, step);
    }
    EXPECT_EQ(steps_in(m_dir), (std::vector<std::int64_t>{400, 300}));
    EXPECT_EQ(CheckpointReader(m_dir).step(), 400);
    // A run resumed from an older checkpoint goes back in time: checkpoints of a later step are
    // from the abandoned trajectory and go once the new one is committed.
    write_checkpoint(m_dir, 350);
    EXPECT_EQ(steps_in(m_dir), (std::vector<std::int64_t>{350, 300}));
}

TEST_F(CheckpointTest, OlderCheckpointsSurviveUntilTheNewOneIsCommitted) {
    write_checkpoint(m_dir, 100);
    write_checkpoint(m_dir, 200);
    {
        CheckpointWriter writer(m_dir, 300);
        writer.put("fluid/u", marker_values(300));
        EXPECT_TRUE(fs::exists(m_dir / "checkpoint_300.h5.tmp"));
        EXPECT_EQ(steps_in(m_dir), (std::vector<std::int64_t>{200, 100}));
        EXPECT_EQ(CheckpointReader(m_dir).step(), 200);
        // Destroyed without commit: as if the run died here.
    }
    EXPECT_FALSE(fs::exists(m_dir / "checkpoint_300.h5.tmp"));
    EXPECT_EQ(steps_in(m_dir), (std::vector<std::int64_t>{200, 100}));
}

TEST_F(CheckpointTest, InterruptedWriteLeftBehindIsIgnored) {
    write_checkpoint(m_dir, 100);
    write_checkpoint(m_dir, 200);
    // A process killed mid-write leaves its temporary: the first half of a real checkpoint.
    std::vector<char> partial = slurp(write_checkpoint(m_dir / "elsewhere", 300));
    partial.resize(partial.size() / 2);
    spill(m_dir / "checkpoint_300.h5.tmp", partial);
    const CheckpointReader reader(m_dir);
    EXPECT_EQ(reader.step(), 200);
    EXPECT_TRUE(reader.warnings().empty());
    // The next commit clears it away.
    write_checkpoint(m_dir, 300);
    EXPECT_EQ(steps_in(m_dir), (std::vector<std::int64_t>{300, 200}));
    EXPECT_EQ(CheckpointReader(m_dir).get_doubles("fluid/u"), marker_values(300));
}

TEST_F(CheckpointTest, OtherFormatVersionIsRefused) {
    write_checkpoint(m_dir, 100);
    {
        Hdf5File file = Hdf5File::create(checkpoint_path(m_dir, 200));
        file.write("fluid/u", std::vector<double>{1.0});
        file.write_attribute("/", "format_version", std::int64_t{99});
        file.write_attribute("/", "step", std::int64_t{200});
        file.commit();
    }
    const std::string message = error_of<InputError>([&] { CheckpointReader reader(m_dir); });
    EXPECT_NE(message.find("checkpoint_200.h5' was written by format version 99, this build "
                           "reads " +
                           std::to_string(k_checkpoint_format_version)),
              std::string::npos)
        << message;
}

TEST_F(CheckpointTest, TruncatedNewestFallsBackWithAWarning) {
    write_checkpoint(m_dir, 100);
    const fs::path newest = write_checkpoint(m_dir, 200);
    std::vector<char> bytes = slurp(newest);
    bytes.resize(bytes.size() / 2);
    spill(newest, bytes);
    const CheckpointReader reader(m_dir);
    EXPECT_EQ(reader.step(), 100);
    EXPECT_EQ(reader.get_doubles("fluid/u"), marker_values(100));
    ASSERT_EQ(reader.warnings().size(), 1U);
    EXPECT_NE(reader.warnings()[0].find("checkpoint_200.h5"), std::string::npos);
    EXPECT_NE(reader.warnings()[0].find("resuming from the older"), std::string::npos);
    EXPECT_NE(reader.warnings()[0].find("checkpoint_100.h5"), std::string::npos);
}

TEST_F(CheckpointTest, FlippedByteInsideADatasetFallsBack) {
    write_checkpoint(m_dir, 100);
    const fs::path newest = write_checkpoint(m_dir, 200);
    std::vector<char> bytes = slurp(newest);
    const std::vector<double> marker = marker_values(200);
    const char* first = reinterpret_cast<const char*>(marker.data());
    const auto begin =
        std::search(bytes.begin(), bytes.end(), first, first + marker.size() * sizeof(double));
    ASSERT_NE(begin, bytes.end()) << "the dataset's raw bytes are not in the file";
    ASSERT_EQ(std::search(begin + 1, bytes.end(), first, first + marker.size() * sizeof(double)),
              bytes.end());
    // One bit of one byte in the middle of the values: HDF5 reads it happily, only the
    // checksum can tell.
    *(begin + 8 * 30 + 3) ^= 0x10;
    spill(newest, bytes);
    EXPECT_NO_THROW(Hdf5File::open_read(newest).read_double("fluid/u"));

    const CheckpointReader reader(m_dir);
    EXPECT_EQ(reader.step(), 100);
    ASSERT_EQ(reader.warnings().size(), 1U);
    EXPECT_NE(reader.warnings()[0].find("dataset 'fluid/u' fails its checksum"), std::string::npos)
        << reader.warnings()[0];
    EXPECT_NE(error_of<InputError>([&] {
                  (void)CheckpointReader::open_file(newest);
              }).find("fails its checksum"),
              std::string::npos);
}

TEST_F(CheckpointTest, AllDamagedIsAnError) {
    const fs::path older = write_checkpoint(m_dir, 100);
    const fs::path newest = write_checkpoint(m_dir, 200);
    spill(older, {'n', 'o', 't', ' ', 'h', 'd', 'f', '5'});
    std::vector<char> bytes = slurp(newest);
    bytes.resize(bytes.size() - 100);
    spill(newest, bytes);
    const std::string message = error_of<InputError>([&] { CheckpointReader reader(m_dir); });
    EXPECT_NE(message.find("no valid checkpoint in"), std::string::npos) << message;
    EXPECT_NE(message.find("checkpoint_200.h5"), std::string::npos) << message;
    EXPECT_NE(message.find("checkpoint_100.h5"), std::string::npos) << message;
}

TEST_F(CheckpointTest, NoCheckpointIsAnError) {
    EXPECT_NE(
        error_of<InputError>([&] { CheckpointReader reader(m_dir); }).find("no checkpoint in"),
        std::string::npos);
    fs::create_directories(m_dir);
    spill(m_dir / "checkpoint_7.h5.tmp", {'x'});
    spill(m_dir / "checkpoint_x.h5", {'x'});
    EXPECT_NE(
        error_of<InputError>([&] { CheckpointReader reader(m_dir); }).find("no checkpoint in"),
        std::string::npos);
}

TEST_F(CheckpointTest, ResumedRunReplacesTheDamagedCheckpoint) {
    write_checkpoint(m_dir, 100);
    const fs::path newest = write_checkpoint(m_dir, 200);
    fs::resize_file(newest, fs::file_size(newest) / 3);
    EXPECT_EQ(CheckpointReader(m_dir).step(), 100);
    // The resumed run reaches step 200 again: its checkpoint replaces the damaged one.
    write_checkpoint(m_dir, 200);
    const CheckpointReader reader(m_dir);
    EXPECT_EQ(reader.step(), 200);
    EXPECT_TRUE(reader.warnings().empty());
    EXPECT_EQ(steps_in(m_dir), (std::vector<std::int64_t>{200, 100}));
}

TEST_F(CheckpointTest, UnwritableDirectoryIsAnIoError) {
    fs::create_directories(m_dir);
    spill(m_dir / "file", {'x'});
    EXPECT_NE(error_of<IoError>([&] {
                  CheckpointWriter writer(m_dir / "file" / "checkpoint", 1);
              }).find("cannot create the checkpoint directory"),
              std::string::npos);
    EXPECT_FALSE(error_of<IoError>([&] { CheckpointWriter writer(m_dir, -1); }).empty());
}
