#include "io/Checkpoint.hpp"

#include "core/Error.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <system_error>
#include <type_traits>
#include <utility>

namespace fibershear {

namespace {

constexpr const char* k_index = "_checkpoint/index";
constexpr const char* k_kind_double = "double";
constexpr const char* k_kind_int64 = "int64";
constexpr const char* k_kind_uint64 = "uint64";
constexpr const char* k_kind_string = "string";

std::string hex64(std::uint64_t value) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(value));
    return buf;
}

template <class T> std::uint64_t checksum_of(std::span<const T> values) {
    return fnv1a64(std::as_bytes(values));
}

std::uint64_t checksum_of(std::string_view text) {
    return fnv1a64(std::as_bytes(std::span<const char>(text.data(), text.size())));
}

/// A string stored as 64-bit words (Hdf5File has no byte datasets); the byte count is the
/// attribute `bytes`, so that trailing padding is not part of the text.
std::vector<std::uint64_t> pack(std::string_view text) {
    std::vector<std::uint64_t> words((text.size() + 7) / 8, 0);
    if (!text.empty()) {
        std::memcpy(words.data(), text.data(), text.size());
    }
    return words;
}

/// Makes a rename durable: the directory entry itself is on disk only after the directory is
/// synced (POSIX; the file's own fsync does not cover it).
void sync_directory(const std::filesystem::path& directory) {
    const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY);
    const bool ok = fd >= 0 && ::fsync(fd) == 0;
    if (fd >= 0) {
        ::close(fd);
    }
    if (!ok) {
        throw IoError("cannot sync the checkpoint directory '" + directory.string() + "'");
    }
}

/// The step of a file name `checkpoint_<digits>.h5`, or nothing.
std::optional<std::int64_t> step_of(const std::string& filename, std::string_view suffix) {
    static const std::string prefix = "checkpoint_";
    if (filename.size() <= prefix.size() + suffix.size() || filename.rfind(prefix, 0) != 0 ||
        filename.compare(filename.size() - suffix.size(), suffix.size(), suffix) != 0) {
        return std::nullopt;
    }
    const std::string digits =
        filename.substr(prefix.size(), filename.size() - prefix.size() - suffix.size());
    if (digits.empty() || digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return std::nullopt;
    }
    return std::stoll(digits);
}

/// Damage found while verifying a checkpoint (the reader falls back past it).
[[noreturn]] void damaged(const std::filesystem::path& file, const std::string& what) {
    throw IoError("checkpoint '" + file.string() + "' is damaged: " + what);
}

/// Reads dataset `name` of kind `kind` from a verified or unverified file and checks its
/// checksum; returns the values. IoError on any damage.
template <class T> std::vector<T> read_checked(const Hdf5File& file, const std::string& name) {
    std::vector<T> values;
    if constexpr (std::is_same_v<T, double>) {
        values = file.read_double(name);
    } else if constexpr (std::is_same_v<T, std::int64_t>) {
        values = file.read_int64(name);
    } else {
        values = file.read_uint64(name);
    }
    const std::string stored = file.read_string_attribute(name, "fnv1a64");
    if (stored != hex64(checksum_of(std::span<const T>(values)))) {
        damaged(file.path(), "dataset '" + name + "' fails its checksum");
    }
    return values;
}

std::string read_checked_string(const Hdf5File& file, const std::string& name) {
    const std::vector<std::uint64_t> words = file.read_uint64(name);
    const std::int64_t bytes = file.read_int_attribute(name, "bytes");
    if (bytes < 0 || static_cast<std::uint64_t>(bytes) > 8 * words.size() ||
        (static_cast<std::uint64_t>(bytes) + 7) / 8 != words.size()) {
        damaged(file.path(), "string '" + name + "' has an impossible length");
    }
    std::string text(static_cast<std::size_t>(bytes), '\0');
    if (bytes > 0) {
        std::memcpy(text.data(), words.data(), text.size());
    }
    if (file.read_string_attribute(name, "fnv1a64") != hex64(checksum_of(text))) {
        damaged(file.path(), "dataset '" + name + "' fails its checksum");
    }
    return text;
}

std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start < text.size()) {
        const std::size_t end = std::min(text.find('\n', start), text.size());
        out.push_back(text.substr(start, end - start));
        start = end + 1;
    }
    return out;
}

} // namespace

std::uint64_t fnv1a64(std::span<const std::byte> bytes) {
    std::uint64_t hash = 14695981039346656037ULL;
    for (const std::byte b : bytes) {
        hash ^= static_cast<std::uint64_t>(b);
        hash *= 1099511628211ULL;
    }
    return hash;
}

std::filesystem::path checkpoint_path(const std::filesystem::path& directory, std::int64_t step) {
    return directory / ("checkpoint_" + std::to_string(step) + ".h5");
}

std::vector<CheckpointEntry> list_checkpoints(const std::filesystem::path& directory) {
    std::vector<CheckpointEntry> out;
    std::error_code ec;
    if (!std::filesystem::is_directory(directory, ec)) {
        return out;
    }
    for (const auto& entry : std::filesystem::directory_iterator(directory, ec)) {
        if (const auto step = step_of(entry.path().filename().string(), ".h5")) {
            out.push_back({*step, entry.path()});
        }
    }
    std::sort(out.begin(), out.end(),
              [](const CheckpointEntry& a, const CheckpointEntry& b) { return a.step > b.step; });
    return out;
}

// ---------------------------------------------------------------------------------------------

CheckpointWriter::CheckpointWriter(std::filesystem::path directory, std::int64_t step)
    : m_directory(std::move(directory)), m_step(step) {
    if (step < 0) {
        throw IoError("checkpoint step must be >= 0 (got " + std::to_string(step) + ")");
    }
    std::error_code ec;
    std::filesystem::create_directories(m_directory, ec);
    if (ec) {
        throw IoError("cannot create the checkpoint directory '" + m_directory.string() +
                      "': " + ec.message());
    }
    m_file.emplace(Hdf5File::create(checkpoint_path(m_directory, m_step)));
}

void CheckpointWriter::check_name(const std::string& name) const {
    if (!m_file) {
        throw IoError("checkpoint " + std::to_string(m_step) + ": put('" + name +
                      "') after commit");
    }
    const bool valid = !name.empty() && name.front() != '/' && name.back() != '/' &&
                       name.find("//") == std::string::npos &&
                       name.find('\n') == std::string::npos &&
                       name.find('\0') == std::string::npos && name.rfind("_checkpoint", 0) != 0;
    if (!valid) {
        throw IoError("checkpoint dataset name '" + name +
                      "' is invalid (empty, '/' at an end, '//', a newline, or reserved "
                      "'_checkpoint')");
    }
    if (std::find(m_names.begin(), m_names.end(), name) != m_names.end()) {
        throw IoError("checkpoint dataset '" + name + "' is put twice");
    }
}

void CheckpointWriter::finish_dataset(const std::string& name, const char* kind,
                                      std::uint64_t checksum) {
    m_file->write_attribute(name, "kind", std::string(kind));
    m_file->write_attribute(name, "fnv1a64", hex64(checksum));
    m_names.push_back(name);
}

void CheckpointWriter::put(const std::string& name, std::span<const double> values) {
    check_name(name);
    m_file->write(name, values);
    finish_dataset(name, k_kind_double, checksum_of(values));
}

void CheckpointWriter::put(const std::string& name, std::span<const std::int64_t> values) {
    check_name(name);
    m_file->write(name, values);
    finish_dataset(name, k_kind_int64, checksum_of(values));
}

void CheckpointWriter::put(const std::string& name, std::span<const std::uint64_t> values) {
    check_name(name);
    m_file->write(name, values);
    finish_dataset(name, k_kind_uint64, checksum_of(values));
}

void CheckpointWriter::put(const std::string& name, double value) {
    put(name, std::span<const double>(&value, 1));
}

void CheckpointWriter::put(const std::string& name, std::int64_t value) {
    put(name, std::span<const std::int64_t>(&value, 1));
}

void CheckpointWriter::put(const std::string& name, std::uint64_t value) {
    put(name, std::span<const std::uint64_t>(&value, 1));
}

void CheckpointWriter::put(const std::string& name, std::string_view text) {
    check_name(name);
    m_file->write(name, std::span<const std::uint64_t>(pack(text)));
    m_file->write_attribute(name, "bytes", static_cast<std::int64_t>(text.size()));
    finish_dataset(name, k_kind_string, checksum_of(text));
}

std::filesystem::path CheckpointWriter::commit() {
    if (!m_file) {
        throw IoError("checkpoint " + std::to_string(m_step) + " is committed already");
    }
    // The writer is spent whatever happens below: a failed commit leaves no temporary.
    Hdf5File file = std::move(*m_file);
    m_file.reset();
    std::string index;
    for (const std::string& name : m_names) {
        index += name;
        index += '\n';
    }
    file.write(k_index, std::span<const std::uint64_t>(pack(index)));
    file.write_attribute(k_index, "bytes", static_cast<std::int64_t>(index.size()));
    file.write_attribute(k_index, "kind", std::string(k_kind_string));
    file.write_attribute(k_index, "fnv1a64", hex64(checksum_of(index)));
    file.write_attribute("/", "program", std::string("fibershear"));
    file.write_attribute("/", "format_version", k_checkpoint_format_version);
    file.write_attribute("/", "step", m_step);
    std::filesystem::path final_path = file.path();
    file.commit();
    sync_directory(m_directory);
    rotate();
    return final_path;
}

void CheckpointWriter::rotate() const {
    bool kept_older = false;
    std::error_code ec;
    for (const CheckpointEntry& entry : list_checkpoints(m_directory)) {
        if (entry.step == m_step) {
            continue;
        }
        if (entry.step < m_step && !kept_older) {
            kept_older = true;
            continue;
        }
        std::filesystem::remove(entry.path, ec);
    }
    // Temporaries of interrupted writes: never read, only in the way.
    for (const auto& entry : std::filesystem::directory_iterator(m_directory, ec)) {
        if (step_of(entry.path().filename().string(), ".h5.tmp")) {
            std::filesystem::remove(entry.path(), ec);
        }
    }
}

// ---------------------------------------------------------------------------------------------

CheckpointReader::CheckpointReader(Hdf5File file, std::int64_t step, std::int64_t version,
                                   std::vector<std::string> names)
    : m_file(std::move(file)), m_step(step), m_version(version), m_names(std::move(names)) {}

CheckpointReader CheckpointReader::verified(const std::filesystem::path& path) {
    Hdf5File file = Hdf5File::open_read(path);
    std::int64_t version = 0;
    try {
        version = file.read_int_attribute("/", "format_version");
    } catch (const IoError&) {
        damaged(path, "no format version (not a fibershear checkpoint?)");
    }
    if (version != k_checkpoint_format_version) {
        throw InputError("checkpoint '" + path.string() + "' was written by format version " +
                         std::to_string(version) + ", this build reads " +
                         std::to_string(k_checkpoint_format_version) +
                         " (resume it with the build that wrote it, or start a new run)");
    }
    const std::int64_t step = file.read_int_attribute("/", "step");
    const std::vector<std::string> names = split_lines(read_checked_string(file, k_index));
    std::error_code ec;
    const auto file_size = std::filesystem::file_size(path, ec);
    for (const std::string& name : names) {
        // A damaged shape could ask for an absurd allocation: no dataset exceeds the file.
        std::size_t count = 1;
        for (const std::size_t d : file.dimensions(name)) {
            if (d != 0 && count > file_size / d) {
                damaged(path, "dataset '" + name + "' has an impossible shape");
            }
            count *= d;
        }
        if (!ec && count > file_size / 8) {
            damaged(path, "dataset '" + name + "' has an impossible shape");
        }
        const std::string kind = file.read_string_attribute(name, "kind");
        if (kind == k_kind_double) {
            read_checked<double>(file, name);
        } else if (kind == k_kind_int64) {
            read_checked<std::int64_t>(file, name);
        } else if (kind == k_kind_uint64) {
            read_checked<std::uint64_t>(file, name);
        } else if (kind == k_kind_string) {
            read_checked_string(file, name);
        } else {
            damaged(path, std::string("dataset '")
                              .append(name)
                              .append("' has an unknown kind '")
                              .append(kind)
                              .append("'"));
        }
    }
    return CheckpointReader(std::move(file), step, version, names);
}

CheckpointReader CheckpointReader::open_file(const std::filesystem::path& file) {
    try {
        return verified(file);
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw InputError(std::string("cannot resume: ") + e.what());
    }
}

CheckpointReader::CheckpointReader(const std::filesystem::path& directory)
    : CheckpointReader([&directory] {
          const std::vector<CheckpointEntry> entries = list_checkpoints(directory);
          if (entries.empty()) {
              throw InputError("no checkpoint in '" + directory.string() +
                               "' (files checkpoint_<step>.h5; is it a run's checkpoint/ "
                               "directory, and was output.checkpoint_every or "
                               "output.checkpoint_wall set?)");
          }
          std::vector<std::string> problems;
          for (const CheckpointEntry& entry : entries) {
              try {
                  CheckpointReader reader = verified(entry.path);
                  if (reader.m_step != entry.step) {
                      damaged(entry.path, "its step attribute is " + std::to_string(reader.m_step));
                  }
                  for (const std::string& p : problems) {
                      reader.m_warnings.push_back(p + "; resuming from the older '" +
                                                  entry.path.string() + "' instead");
                  }
                  return reader;
              } catch (const InputError&) {
                  throw;
              } catch (const IoError& e) {
                  problems.emplace_back(e.what());
              } catch (const std::exception& e) {
                  // A damaged file can make HDF5 or an allocation fail in other ways.
                  problems.push_back("checkpoint '" + entry.path.string() +
                                     "' is damaged: " + e.what());
              }
          }
          std::string message = "no valid checkpoint in '" + directory.string() + "':";
          for (const std::string& p : problems) {
              message += "\n  " + p;
          }
          throw InputError(message);
      }()) {}

bool CheckpointReader::contains(const std::string& name) const {
    return std::find(m_names.begin(), m_names.end(), name) != m_names.end();
}

std::string CheckpointReader::kind_of(const std::string& name) const {
    if (!contains(name)) {
        throw InputError("checkpoint '" + path().string() + "' has no dataset '" + name +
                         "' (written by another version of the model?)");
    }
    return m_file.read_string_attribute(name, "kind");
}

namespace {

[[noreturn]] void wrong_kind(const std::filesystem::path& path, const std::string& name,
                             const std::string& kind, const char* wanted) {
    throw InputError("checkpoint '" + path.string() + "': dataset '" + name + "' holds " + kind +
                     " values, not " + wanted);
}

template <class T>
T single(const std::filesystem::path& path, const std::string& name, const std::vector<T>& v) {
    if (v.size() != 1) {
        throw InputError("checkpoint '" + path.string() + "': dataset '" + name + "' holds " +
                         std::to_string(v.size()) + " values, not one");
    }
    return v.front();
}

template <class T>
void copy_exact(const std::filesystem::path& path, const std::string& name, const std::vector<T>& v,
                std::span<T> out) {
    if (v.size() != out.size()) {
        throw InputError("checkpoint '" + path.string() + "': dataset '" + name + "' holds " +
                         std::to_string(v.size()) + " values, this case needs " +
                         std::to_string(out.size()) + " (another grid or fiber count?)");
    }
    std::copy(v.begin(), v.end(), out.begin());
}

} // namespace

std::vector<double> CheckpointReader::get_doubles(const std::string& name) const {
    const std::string kind = kind_of(name);
    if (kind != k_kind_double) {
        wrong_kind(path(), name, kind, k_kind_double);
    }
    return read_checked<double>(m_file, name);
}

std::vector<std::int64_t> CheckpointReader::get_int64s(const std::string& name) const {
    const std::string kind = kind_of(name);
    if (kind != k_kind_int64) {
        wrong_kind(path(), name, kind, k_kind_int64);
    }
    return read_checked<std::int64_t>(m_file, name);
}

std::vector<std::uint64_t> CheckpointReader::get_uint64s(const std::string& name) const {
    const std::string kind = kind_of(name);
    if (kind != k_kind_uint64) {
        wrong_kind(path(), name, kind, k_kind_uint64);
    }
    return read_checked<std::uint64_t>(m_file, name);
}

double CheckpointReader::get_double(const std::string& name) const {
    return single(path(), name, get_doubles(name));
}

std::int64_t CheckpointReader::get_int64(const std::string& name) const {
    return single(path(), name, get_int64s(name));
}

std::uint64_t CheckpointReader::get_uint64(const std::string& name) const {
    return single(path(), name, get_uint64s(name));
}

std::string CheckpointReader::get_string(const std::string& name) const {
    const std::string kind = kind_of(name);
    if (kind != k_kind_string) {
        wrong_kind(path(), name, kind, k_kind_string);
    }
    return read_checked_string(m_file, name);
}

void CheckpointReader::read(const std::string& name, std::span<double> out) const {
    copy_exact(path(), name, get_doubles(name), out);
}

void CheckpointReader::read(const std::string& name, std::span<std::int64_t> out) const {
    copy_exact(path(), name, get_int64s(name), out);
}

void CheckpointReader::read(const std::string& name, std::span<std::uint64_t> out) const {
    copy_exact(path(), name, get_uint64s(name), out);
}

} // namespace fibershear
