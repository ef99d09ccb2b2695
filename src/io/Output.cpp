#include "io/Output.hpp"

#include "core/Error.hpp"

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <unistd.h>

namespace fibershear {

namespace {

std::string errno_text() {
    return std::strerror(errno);
}

} // namespace

std::optional<std::string> read_whole_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return std::nullopt;
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) {
        throw IoError("error while reading " + path.string());
    }
    return text.str();
}

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
    // The temporary file lives in the target's directory so that rename() is atomic.
    std::filesystem::path tmp = path;
    tmp += ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        throw IoError("cannot create " + tmp.string() + ": " + errno_text());
    }
    const char* data = content.data();
    std::size_t left = content.size();
    while (left > 0) {
        const ssize_t written = ::write(fd, data, left);
        if (written < 0) {
            if (errno == EINTR) {
                continue;
            }
            const std::string why = errno_text();
            ::close(fd);
            ::unlink(tmp.c_str());
            throw IoError("cannot write " + tmp.string() + ": " + why);
        }
        data += written;
        left -= static_cast<std::size_t>(written);
    }
    // fsync before rename: after a crash the file is the old one or the complete new one.
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        const std::string why = errno_text();
        ::unlink(tmp.c_str());
        throw IoError("cannot write " + tmp.string() + ": " + why);
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string why = errno_text();
        ::unlink(tmp.c_str());
        throw IoError("cannot rename " + tmp.string() + " to " + path.string() + ": " + why);
    }
}

void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value) {
    write_file_atomic(path, value.dump(2) + "\n");
}

void check_run_directory(const std::filesystem::path& dir, bool force) {
    std::error_code ec;
    const auto status = std::filesystem::status(dir, ec);
    if (!std::filesystem::exists(status)) {
        return;
    }
    if (!std::filesystem::is_directory(status)) {
        throw InputError("output directory '" + dir.string() + "' exists and is not a directory");
    }
    if (!force && !std::filesystem::is_empty(dir, ec)) {
        throw InputError("output directory '" + dir.string() +
                         "' exists and is not empty (use --force to write into it)");
    }
}

void create_run_directory(const std::filesystem::path& dir, bool force) {
    check_run_directory(dir, force);
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
        throw IoError("cannot create output directory '" + dir.string() + "': " + ec.message());
    }
}

std::string format_number(double value) {
    if (std::isnan(value)) {
        return "nan";
    }
    if (std::isinf(value)) {
        return value > 0 ? "inf" : "-inf";
    }
    char buf[64];
    const auto result = std::to_chars(buf, buf + sizeof buf, value);
    return std::string(buf, result.ptr);
}

CsvWriter::CsvWriter(const std::filesystem::path& path, std::vector<std::string> columns,
                     bool append)
    : m_path(path), m_columns(std::move(columns)),
      m_out(path, append ? std::ios::app : std::ios::trunc) {
    if (!m_out) {
        throw IoError("cannot create " + m_path.string());
    }
    if (append) {
        return;
    }
    for (std::size_t c = 0; c < m_columns.size(); ++c) {
        m_out << (c == 0 ? "" : ",") << m_columns[c];
    }
    m_out << "\n" << std::flush;
    if (!m_out) {
        throw IoError("cannot write " + m_path.string());
    }
}

void CsvWriter::write_row(const std::vector<std::optional<double>>& values) {
    if (values.size() != m_columns.size()) {
        throw IoError(m_path.string() + ": row of " + std::to_string(values.size()) +
                      " values for " + std::to_string(m_columns.size()) + " columns");
    }
    std::string row;
    for (std::size_t c = 0; c < values.size(); ++c) {
        if (c > 0) {
            row += ',';
        }
        if (values[c]) {
            row += format_number(*values[c]);
        }
    }
    row += '\n';
    m_out << row << std::flush;
    if (!m_out) {
        throw IoError("cannot write " + m_path.string() + " (disk full?)");
    }
}

void write_csv_atomic(const std::filesystem::path& path, const std::vector<std::string>& columns,
                      const std::vector<std::vector<double>>& rows) {
    std::string text;
    for (std::size_t c = 0; c < columns.size(); ++c) {
        text += c == 0 ? "" : ",";
        text += columns[c];
    }
    text += '\n';
    for (const auto& row : rows) {
        for (std::size_t c = 0; c < row.size(); ++c) {
            text += c == 0 ? "" : ",";
            text += format_number(row[c]);
        }
        text += '\n';
    }
    write_file_atomic(path, text);
}

LogFile::LogFile(const std::filesystem::path& path, bool append)
    : m_path(path), m_out(path, append ? std::ios::app : std::ios::trunc) {
    if (!m_out) {
        throw IoError("cannot create " + m_path.string());
    }
}

void LogFile::line(std::string_view text) {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm utc{};
    gmtime_r(&now, &utc);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &utc);
    m_out << stamp << " " << text << "\n" << std::flush;
    if (!m_out) {
        throw IoError("cannot write " + m_path.string() + " (disk full?)");
    }
}

void LogFile::warning(std::string_view text) {
    line("warning: " + std::string(text));
}

} // namespace fibershear
