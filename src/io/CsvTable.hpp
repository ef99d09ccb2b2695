#pragma once
/// \file CsvTable.hpp
/// A small reader for the CSV files fibershear writes and reads back (timeseries.csv,
/// sweep.csv, the reference tables): a header line, then rows of cells; empty cells allowed,
/// cells with commas in double quotes ("" for a quote), lines starting with '#' and blank
/// lines skipped. Every cell is kept as text; numeric access parses on demand.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

class CsvTable {
  public:
    /// Parses CSV text; `source` names it in error messages. Throws InputError for a missing
    /// header, a duplicate column name, a row with more cells than the header or an unclosed
    /// quote. Rows with fewer cells are padded with empty cells.
    static CsvTable parse(std::string_view text, const std::string& source = "csv");
    /// Reads and parses a file; IoError when it cannot be read.
    static CsvTable read(const std::filesystem::path& path);

    const std::vector<std::string>& columns() const { return m_columns; }
    std::size_t rows() const { return m_rows.size(); }
    bool has_column(std::string_view name) const;
    /// Index of column `name`; InputError naming the file and the columns it has otherwise.
    std::size_t column_index(std::string_view name) const;

    /// Text of a cell (empty for an empty cell).
    const std::string& cell(std::size_t row, std::size_t column) const;
    /// The number in a cell, std::nullopt for an empty cell; InputError for text that is not
    /// a number (naming the row and column).
    std::optional<double> number(std::size_t row, std::size_t column) const;

    /// A whole column as numbers, NaN for empty cells (InputError for non-numeric text).
    std::vector<double> numbers(std::string_view column) const;
    /// A whole column as text.
    std::vector<std::string> texts(std::string_view column) const;

    /// Where the table came from, for messages.
    const std::string& source() const { return m_source; }

  private:
    std::string m_source;
    std::vector<std::string> m_columns;
    std::vector<std::vector<std::string>> m_rows;
};

/// One CSV cell: quoted when it holds a comma, a quote or a line break.
std::string csv_escape(std::string_view text);

} // namespace fibershear
