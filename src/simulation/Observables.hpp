#pragma once
/// \file Observables.hpp
/// The time-series quantities of a run: the columns of timeseries.csv in the order of DESIGN.md
/// section 6, each either computed at an output step or absent (an empty cell).

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace fibershear {

/// The time-series columns, in timeseries.csv order.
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
    count
};

inline constexpr std::size_t column_count = static_cast<std::size_t>(Column::count);

/// The column names of timeseries.csv (DESIGN.md section 6), indexed by Column.
inline constexpr std::array<std::string_view, column_count> column_names{
    "strain",          "eta_r",          "eta_hydro",          "eta_contact",
    "N1",              "N2",             "N1_contact",         "N2_contact",
    "reynolds_stress", "mu_avg",         "friction_ratio",     "contacts_per_fiber",
    "end_to_end",      "orbit_constant", "wall_shear_stress",  "max_overlap",
    "max_divergence"};

/// One row of the time series. Stresses in eta gamma_dot.
struct Observables {
    std::array<std::optional<double>, column_count> values{};

    void set(Column c, double v) { values[static_cast<std::size_t>(c)] = v; }
    std::optional<double> get(Column c) const { return values[static_cast<std::size_t>(c)]; }
};

} // namespace fibershear
