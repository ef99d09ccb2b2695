#pragma once
/// \file Output.hpp
/// Safe output files: whole files written atomically (a temporary file in the
/// same directory, then rename), time series appended and flushed row by row, JSON summaries,
/// the run directory that refuses to overwrite a non-empty one, and the run's log.
/// Failures throw IoError (exit status 4); a refused run directory throws InputError (2).

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

/// The whole content of `path` (bytes as they are), or nullopt when it cannot be opened.
/// Throws IoError when it opens but a read fails.
std::optional<std::string> read_whole_file(const std::filesystem::path& path);

/// Writes `content` to `path` atomically: readers see the old file or the whole new one.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// Writes `value` as indented JSON (a trailing newline) atomically.
void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value);

/// Checks that `dir` may be used as a run directory: it does not exist, is empty, or `force`
/// is set. Throws InputError otherwise, or when `dir` exists and is not a directory. Touches
/// nothing: call before anything else is written.
void check_run_directory(const std::filesystem::path& dir, bool force);

/// check_run_directory, then creates `dir` (and its parents). IoError if that fails.
void create_run_directory(const std::filesystem::path& dir, bool force);

/// Shortest text that reads back to exactly `value` (std::to_chars); "nan", "inf", "-inf".
std::string format_number(double value);

/// A CSV time series: the header on construction, then one row per call, flushed at once so
/// that an interrupted run keeps every row it reported. Empty cells for values not computed.
class CsvWriter {
  public:
    /// Creates (truncates) `path` and writes the header line; with `append`, continues an
    /// existing file (a resumed run, header already there) and writes nothing now.
    CsvWriter(const std::filesystem::path& path, std::vector<std::string> columns,
              bool append = false);
    /// One row, one value per column (std::nullopt: an empty cell). IoError on a write failure
    /// or a row of the wrong length (a logic error of the caller, reported loudly).
    void write_row(const std::vector<std::optional<double>>& values);
    const std::vector<std::string>& columns() const { return m_columns; }

  private:
    std::filesystem::path m_path;
    std::vector<std::string> m_columns;
    std::ofstream m_out;
};

/// Writes a whole CSV table (header and rows, every value present) atomically.
void write_csv_atomic(const std::filesystem::path& path, const std::vector<std::string>& columns,
                      const std::vector<std::vector<double>>& rows);

/// The run's log.txt: timestamped lines, flushed each line.
class LogFile {
  public:
    /// Creates (truncates) `path`; with `append`, continues it (a resumed run).
    explicit LogFile(const std::filesystem::path& path, bool append = false);
    void line(std::string_view text);
    void warning(std::string_view text); ///< a line starting "warning: "

  private:
    std::filesystem::path m_path;
    std::ofstream m_out;
};

} // namespace fibershear
