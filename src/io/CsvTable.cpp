#include "io/CsvTable.hpp"

#include "core/Error.hpp"
#include "io/Output.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace fibershear {

namespace {

/// Splits CSV text into records of cells (RFC 4180 quoting), skipping '#' comment lines and
/// blank lines outside quotes.
std::vector<std::vector<std::string>> split_records(std::string_view text,
                                                    const std::string& source) {
    std::vector<std::vector<std::string>> records;
    std::size_t i = 0;
    const std::size_t n = text.size();
    while (i < n) {
        // Start of a line: skip comments and blank lines.
        if (text[i] == '#') {
            while (i < n && text[i] != '\n') {
                ++i;
            }
            ++i;
            continue;
        }
        if (text[i] == '\n' || text[i] == '\r') {
            ++i;
            continue;
        }
        std::vector<std::string> record;
        std::string cell;
        bool quoted = false;
        bool end_of_record = false;
        while (i < n && !end_of_record) {
            const char c = text[i];
            if (quoted) {
                if (c == '"') {
                    if (i + 1 < n && text[i + 1] == '"') {
                        cell += '"';
                        ++i;
                    } else {
                        quoted = false;
                    }
                } else {
                    cell += c;
                }
            } else if (c == '"') {
                quoted = true;
            } else if (c == ',') {
                record.push_back(std::move(cell));
                cell.clear();
            } else if (c == '\n') {
                end_of_record = true;
            } else if (c != '\r') {
                cell += c;
            }
            ++i;
        }
        if (quoted) {
            throw InputError(source + ": unclosed quote in record " +
                             std::to_string(records.size() + 1));
        }
        record.push_back(std::move(cell));
        records.push_back(std::move(record));
    }
    return records;
}

std::string trim(const std::string& s) {
    const auto first = s.find_first_not_of(" \t");
    if (first == std::string::npos) {
        return {};
    }
    const auto last = s.find_last_not_of(" \t");
    return s.substr(first, last - first + 1);
}

} // namespace

CsvTable CsvTable::parse(std::string_view text, const std::string& source) {
    CsvTable table;
    table.m_source = source;
    auto records = split_records(text, source);
    if (records.empty()) {
        throw InputError(source + ": no header line");
    }
    for (auto& name : records.front()) {
        name = trim(name);
        for (const auto& existing : table.m_columns) {
            if (existing == name) {
                throw InputError(std::string(source)
                                     .append(": column '")
                                     .append(name)
                                     .append("' appears twice in the header"));
            }
        }
        table.m_columns.push_back(name);
    }
    for (std::size_t r = 1; r < records.size(); ++r) {
        auto& row = records[r];
        if (row.size() > table.m_columns.size()) {
            throw InputError(source + ": row " + std::to_string(r) + " has " +
                             std::to_string(row.size()) + " cells but the header has " +
                             std::to_string(table.m_columns.size()) + " columns");
        }
        for (auto& c : row) {
            c = trim(c);
        }
        row.resize(table.m_columns.size());
        table.m_rows.push_back(std::move(row));
    }
    return table;
}

CsvTable CsvTable::read(const std::filesystem::path& path) {
    const std::optional<std::string> text = read_whole_file(path);
    if (!text) {
        throw IoError("cannot read " + path.string());
    }
    return parse(*text, path.string());
}

bool CsvTable::has_column(std::string_view name) const {
    for (const auto& c : m_columns) {
        if (c == name) {
            return true;
        }
    }
    return false;
}

std::size_t CsvTable::column_index(std::string_view name) const {
    for (std::size_t i = 0; i < m_columns.size(); ++i) {
        if (m_columns[i] == name) {
            return i;
        }
    }
    std::string available;
    for (const auto& c : m_columns) {
        available += (available.empty() ? "" : ", ") + c;
    }
    throw InputError(m_source + ": no column '" + std::string(name) + "' (columns: " + available +
                     ")");
}

const std::string& CsvTable::cell(std::size_t row, std::size_t column) const {
    return m_rows.at(row).at(column);
}

std::optional<double> CsvTable::number(std::size_t row, std::size_t column) const {
    const std::string& text = cell(row, column);
    if (text.empty()) {
        return std::nullopt;
    }
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size()) {
        throw InputError(m_source + ": row " + std::to_string(row + 1) + ", column '" +
                         m_columns[column] + "': '" + text + "' is not a number");
    }
    return value;
}

std::vector<double> CsvTable::numbers(std::string_view column) const {
    const std::size_t c = column_index(column);
    std::vector<double> out(m_rows.size());
    for (std::size_t r = 0; r < m_rows.size(); ++r) {
        out[r] = number(r, c).value_or(std::nan(""));
    }
    return out;
}

std::vector<std::string> CsvTable::texts(std::string_view column) const {
    const std::size_t c = column_index(column);
    std::vector<std::string> out(m_rows.size());
    for (std::size_t r = 0; r < m_rows.size(); ++r) {
        out[r] = m_rows[r][c];
    }
    return out;
}

std::string csv_escape(std::string_view text) {
    if (text.find_first_of(",\"\n\r") == std::string_view::npos) {
        return std::string(text);
    }
    std::string out = "\"";
    for (char c : text) {
        if (c == '"') {
            out += '"';
        }
        out += c;
    }
    out += '"';
    return out;
}

} // namespace fibershear
