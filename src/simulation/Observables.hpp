#pragma once
/// \file Observables.hpp
/// The time-series quantities of a run: the columns of timeseries.csv in the order of
/// docs/design.md section 6, each either computed at an output step or absent (an empty cell).

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace fibershear {

/// The time-series columns, in timeseries.csv order. A new column is added here and in
/// column_table below (the static_assert refuses a table out of step with the enum).
enum class Column : std::size_t {
    strain,
    eta_r,
    eta_hydro,
    eta_contact,
    N1,
    N2,
    N1_contact,
    N2_contact,
    reynolds_stress,
    mu_avg,
    friction_ratio,
    contacts_per_fiber,
    end_to_end,
    orbit_constant,
    wall_shear_stress,
    max_overlap,
    max_divergence,
    mu_load,
    sliding_fraction,
    core_shear_rate,
    count
};

inline constexpr std::size_t column_count = static_cast<std::size_t>(Column::count);

/// A column and its name in timeseries.csv and summary.json.
struct ColumnName {
    Column column;
    std::string_view name;
};

/// Every column with its name (docs/design.md section 6), in enum order.
inline constexpr std::array<ColumnName, column_count> column_table{{
    {Column::strain, "strain"},
    {Column::eta_r, "eta_r"},
    {Column::eta_hydro, "eta_hydro"},
    {Column::eta_contact, "eta_contact"},
    {Column::N1, "N1"},
    {Column::N2, "N2"},
    {Column::N1_contact, "N1_contact"},
    {Column::N2_contact, "N2_contact"},
    {Column::reynolds_stress, "reynolds_stress"},
    {Column::mu_avg, "mu_avg"},
    {Column::friction_ratio, "friction_ratio"},
    {Column::contacts_per_fiber, "contacts_per_fiber"},
    {Column::end_to_end, "end_to_end"},
    {Column::orbit_constant, "orbit_constant"},
    {Column::wall_shear_stress, "wall_shear_stress"},
    {Column::max_overlap, "max_overlap"},
    {Column::max_divergence, "max_divergence"},
    {Column::mu_load, "mu_load"},
    {Column::sliding_fraction, "sliding_fraction"},
    {Column::core_shear_rate, "core_shear_rate"},
}};

/// Whether entry i of column_table is Column i with a name, for every i.
constexpr bool column_table_in_enum_order() {
    for (std::size_t i = 0; i < column_count; ++i) {
        if (static_cast<std::size_t>(column_table[i].column) != i || column_table[i].name.empty()) {
            return false;
        }
    }
    return true;
}
static_assert(column_table_in_enum_order(),
              "column_table must list every Column once, in enum order, each with its name");

/// The column names of timeseries.csv, indexed by Column.
inline constexpr std::array<std::string_view, column_count> column_names = [] {
    std::array<std::string_view, column_count> names{};
    for (std::size_t i = 0; i < column_count; ++i) {
        names[i] = column_table[i].name;
    }
    return names;
}();

/// One row of the time series. Stresses in eta gamma_dot.
struct Observables {
    std::array<std::optional<double>, column_count> values{};

    void set(Column c, double v) { values[static_cast<std::size_t>(c)] = v; }
    std::optional<double> get(Column c) const { return values[static_cast<std::size_t>(c)]; }
};

} // namespace fibershear
