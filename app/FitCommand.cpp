// `fibershear fit` (docs/design.md section 6, docs/rheology.md "Commands") and the column
// handling that `plot --fit` shares with it (FitSetup.hpp).
#include "AnalysisCommands.hpp"
#include "FitSetup.hpp"

#include "core/Error.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <ostream>

namespace fibershear {

namespace {

namespace fs = std::filesystem;

std::string default_x(const std::string& model) {
    return model == "power-law" ? "contact.shear_rate" : "fibers.volume_fraction";
}

std::function<FitResult(const FitData&)> fitter(const std::string& model,
                                                std::optional<double> beta) {
    if (model == "power-law") {
        if (beta) {
            throw InputError("fit: --beta applies to --model maron-pierce only");
        }
        return [](const FitData& d) { return fit_power_law(d); };
    }
    MaronPierceOptions options;
    options.beta = beta;
    return [options](const FitData& d) { return fit_maron_pierce(d, options); };
}

std::string law_text(const std::string& model) {
    return model == "power-law" ? "y = k x^-m" : "y = alpha (1 - x/phi_m)^-beta";
}

nlohmann::ordered_json fit_json(const FitResult& fit) {
    nlohmann::ordered_json j;
    nlohmann::ordered_json parameters = nlohmann::ordered_json::object();
    for (const FitParameter& p : fit.parameters) {
        parameters[p.name] = {{"value", p.value}, {"stderr", p.stderr_value}, {"fixed", p.fixed}};
    }
    j["parameters"] = parameters;
    j["chi2"] = fit.chi2;
    j["dof"] = fit.dof;
    j["weighted"] = fit.weighted;
    j["iterations"] = fit.iterations;
    nlohmann::ordered_json residuals = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < fit.x.size(); ++i) {
        residuals.push_back({{"x", fit.x[i]}, {"residual", fit.residuals[i]}});
    }
    j["residuals"] = residuals;
    return j;
}

} // namespace

void check_model(const std::string& model) {
    if (model != "power-law" && model != "maron-pierce") {
        throw InputError("fit: --model must be power-law or maron-pierce, got '" + model + "'");
    }
}

FitSetup fit_setup(const CsvTable& table, const std::string& model, const std::string& x_column,
                   const std::string& y_column, const std::string& group_by, bool unweighted) {
    FitSetup setup;
    setup.x_column = x_column.empty() ? default_x(model) : x_column;
    setup.y_column = y_column.empty() ? std::string("eta_r") : y_column;
    setup.data.x = table.numbers(setup.x_column);
    setup.data.y = table.numbers(setup.y_column);
    const std::string err = setup.y_column + "_stderr";
    if (!unweighted && table.has_column(err)) {
        setup.stderr_column = err;
        setup.data.y_stderr = table.numbers(err);
    }
    if (!group_by.empty()) {
        setup.groups = table.texts(group_by);
    }
    return setup;
}

std::vector<GroupFit> run_fits(const FitSetup& setup, const std::string& model,
                               std::optional<double> beta) {
    const auto fit = fitter(model, beta);
    if (setup.groups.empty()) {
        return {GroupFit{"", fit(setup.data)}};
    }
    return fit_groups(setup.data, setup.groups, fit);
}

std::string short_number(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

int command_fit(const FitCommand& command, std::ostream& out) {
    check_model(command.model);
    if (!fs::is_regular_file(command.file)) {
        throw InputError("fit: " + command.file + ": no such file");
    }
    const CsvTable table = CsvTable::read(command.file);
    const FitSetup setup = fit_setup(table, command.model, command.x_column, command.y_column,
                                     command.group_by, command.unweighted);
    const std::vector<GroupFit> fits = run_fits(setup, command.model, command.beta);

    if (command.json) {
        nlohmann::ordered_json j;
        j["model"] = command.model;
        j["file"] = command.file;
        j["x"] = setup.x_column;
        j["y"] = setup.y_column;
        j["stderr_column"] = nullptr;
        if (!setup.stderr_column.empty()) {
            j["stderr_column"] = setup.stderr_column;
        }
        if (command.group_by.empty()) {
            const nlohmann::ordered_json one = fit_json(fits.front().fit);
            for (const auto& [key, value] : one.items()) {
                j[key] = value;
            }
        } else {
            j["group_by"] = command.group_by;
            nlohmann::ordered_json groups = nlohmann::ordered_json::array();
            for (const GroupFit& g : fits) {
                nlohmann::ordered_json entry;
                entry["group"] = g.group;
                const nlohmann::ordered_json one = fit_json(g.fit);
                for (const auto& [key, value] : one.items()) {
                    entry[key] = value;
                }
                groups.push_back(entry);
            }
            j["groups"] = groups;
        }
        out << j.dump(2) << "\n";
        return 0;
    }

    out << "fit " << command.model << ": " << law_text(command.model) << ", x = " << setup.x_column
        << ", y = " << setup.y_column << ", "
        << (setup.stderr_column.empty() ? std::string("unweighted")
                                        : "weighted by " + setup.stderr_column)
        << " (" << command.file << ")\n";
    for (const GroupFit& g : fits) {
        if (!command.group_by.empty()) {
            out << "\n" << command.group_by << " = " << g.group << ":\n";
        }
        out << describe_fit(g.fit);
    }
    return 0;
}

} // namespace fibershear
