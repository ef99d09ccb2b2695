#pragma once
/// \file Config.hpp
/// The input file: TOML (toml++) to validated `Parameters`, `--set section.key=value`
/// overrides, and the fully resolved configuration written back as TOML (docs/design.md sections 2
/// and 6, docs/input.md). Every error is an `InputError` whose message names the key and the
/// allowed range; nothing here writes a file.

#include "core/Parameters.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

/// One documented input key (docs/input.md lists the same keys with the same unit, range
/// and default).
struct KeyInfo {
    std::string_view name;          ///< "section.key"
    std::string_view unit;          ///< "L", "1/gamma_dot", "-" ...
    std::string_view range;         ///< allowed values, as the error messages state them
    std::string_view meaning;       ///< one line
    std::string_view default_value; ///< as config.toml writes it, or how it is derived
};

/// Every key the input file accepts, in the order of the resolved config. One table in
/// Config.cpp gives each key its unit, range, default, member of Parameters, and how it is
/// read, checked and written: parse_config, validate and to_toml all walk it.
const std::vector<KeyInfo>& config_keys();

/// The known key nearest to `key` (Levenshtein distance), for "did you mean" hints; empty
/// when nothing is reasonably close.
std::string closest_key(std::string_view key);

/// One `--set` override split at the first '=': key "section.key", value TOML text.
struct Override {
    std::string key;
    std::string value;
};

/// Splits "section.key=value"; throws InputError when there is no '=' or the key is not of the
/// form section.key.
Override parse_override(std::string_view text);

/// Parses TOML text (empty text: the built-in default case), applies the overrides in order
/// (each value parsed as a TOML value; a bare word that is not a number, boolean or array is a
/// string), reads every key into Parameters, resolves defaults that depend on other keys
/// (time.average_from = strain / 2) and validates. `source` names the input in messages.
Parameters parse_config(std::string_view toml_text, const std::vector<std::string>& overrides = {},
                        std::string_view source = "input");

/// The built-in default case of `fibershear run` without a case file, as TOML: a small sheared
/// suspension (phi = 0.1, AR 16, random placement, 2 x 2 x 2 L on 32^3 cells, strain 3) that
/// runs in a couple of minutes on 2 cores. Keys it does not set keep their defaults
/// (Parameters.hpp); time.average_from follows the strain (strain / 2) unless set.
std::string_view default_case_toml();

/// parse_config on the contents of `file`, or on default_case_toml() when `file` is empty.
/// A file that cannot be read is an InputError (bad input, exit status 2).
Parameters load_config(const std::optional<std::filesystem::path>& file,
                       const std::vector<std::string>& overrides = {});

/// Checks every range and cross-key constraint of `params`; throws InputError naming the key.
void validate(const Parameters& params);

/// The largest time step the flow solver is known to be stable with in this box
/// (fluid/FluidKernels.hpp advective_dt_limit), in 1/gamma_dot.
double stable_dt_limit(const DomainParams& domain, double cfl_limit);

/// The resolved configuration as TOML, every key spelled out, in config_keys() order, floats
/// in shortest round-trip form: parse_config(to_toml(p)) == p.
std::string to_toml(const Parameters& params);

/// The resolved configuration as JSON (the same tree as to_toml), for summary.json.
nlohmann::json to_json(const Parameters& params);

/// Number of fibers a case asks for: the explicit list's size, or the nearest integer to
/// phi V / ((pi/4) r_p^2) for a placement at fibers.volume_fraction.
long requested_fiber_count(const Parameters& params);

/// Shortest decimal text that reads back to exactly `value` (std::to_chars), with a ".0" added
/// to integral values so that TOML reads them as floats.
std::string format_real(double value);

} // namespace fibershear
