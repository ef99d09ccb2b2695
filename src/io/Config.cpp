#include "io/Config.hpp"

#include "core/Error.hpp"
#include "fluid/FluidKernels.hpp"
#include "io/Output.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <type_traits>
#include <utility>

namespace fibershear {

namespace {

constexpr std::array<std::string_view, 11> k_sections{
    "flow",     "domain", "time",   "fibers", "contact", "lubrication",
    "coupling", "walls",  "output", "limits", "start"};

const KeyInfo& key_info(std::string_view key) {
    for (const KeyInfo& info : config_keys()) {
        if (info.name == key) {
            return info;
        }
    }
    throw std::logic_error("fibershear: undocumented key " + std::string(key));
}

/// The value of a node as the user would write it in TOML, for error messages.
std::string show(const toml::node& node) {
    // Arrays, tables and floats are written here, not by toml++'s formatter: its layout
    // heuristic takes log10 of each float of an array, which is undefined behaviour for
    // |x| < 0.1 (toml_formatter.inl, found by the config fuzz target on "[1e-4, ...]").
    if (const auto* array = node.as_array()) {
        std::string text = "[";
        for (std::size_t i = 0; i < array->size(); ++i) {
            text += (i ? ", " : "") + show(*array->get(i));
        }
        return text + "]";
    }
    if (const auto* table = node.as_table()) {
        std::string text = "{";
        bool first = true;
        for (const auto& [key, value] : *table) {
            text += (first ? "" : ", ") + std::string(key.str()) + " = " + show(value);
            first = false;
        }
        return text + "}";
    }
    if (const auto* real = node.as_floating_point()) {
        return format_real(real->get());
    }
    std::ostringstream os;
    node.visit([&os](const auto& value) { os << value; });
    std::string text = os.str();
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
}

std::string show(const std::array<double, 3>& v) {
    std::ostringstream os;
    os << '[' << format_real(v[0]) << ", " << format_real(v[1]) << ", " << format_real(v[2]) << ']';
    return os.str();
}

std::string show(const std::array<int, 3>& v) {
    std::ostringstream os;
    os << '[' << v[0] << ", " << v[1] << ", " << v[2] << ']';
    return os.str();
}

/// "key = value: must be <range>", the range text taken from the key's documentation so that
/// docs/input.md and the messages cannot drift apart.
[[noreturn]] void out_of_range(std::string_view key, const std::string& value_text) {
    throw InputError(std::string(key) + " = " + value_text + ": must be " +
                     std::string(key_info(key).range));
}

[[noreturn]] void wrong_type(std::string_view key, std::string_view expected,
                             const toml::node& node) {
    std::ostringstream os;
    os << key << " must be " << expected << " (got " << node.type() << " " << show(node) << ")";
    throw InputError(os.str());
}

/// A number as a message shows it: shortest form, no ".0" ("flow.reynolds = -1").
std::string message_number(double value) {
    std::string text = format_real(value);
    if (text.size() > 2 && text.compare(text.size() - 2, 2, ".0") == 0) {
        text.resize(text.size() - 2);
    }
    return text;
}

/// The enum value spelled `text` in the input file; anything else is out of range.
template <typename Enum> Enum parse_choice(std::string_view key, const std::string& text) {
    const auto& names = Choices<Enum>::names;
    const auto at = std::find(names.begin(), names.end(), text);
    if (at == names.end()) {
        out_of_range(key, "\"" + text + "\"");
    }
    return static_cast<Enum>(at - names.begin());
}

std::string quoted(std::string_view choice) {
    return "\"" + std::string(choice) + "\"";
}

double as_real(std::string_view key, const toml::node& node) {
    if (const auto* f = node.as_floating_point()) {
        return f->get();
    }
    if (const auto* i = node.as_integer()) {
        return static_cast<double>(i->get());
    }
    wrong_type(key, "a number", node);
}

long long as_integer(std::string_view key, const toml::node& node) {
    if (const auto* i = node.as_integer()) {
        return i->get();
    }
    wrong_type(key, "an integer", node);
}

std::array<double, 3> as_real3(std::string_view key, const toml::node& node) {
    const auto* arr = node.as_array();
    if (arr == nullptr || arr->size() != 3) {
        wrong_type(key, "an array of 3 numbers", node);
    }
    std::array<double, 3> out{};
    std::size_t d = 0;
    for (const toml::node& item : *arr) {
        if (!item.is_integer() && !item.is_floating_point()) {
            wrong_type(key, "an array of 3 numbers", node);
        }
        out[d++] = as_real(key, item);
    }
    return out;
}

/// Reads the keys of one table (a section or a [[fibers.list]] entry), refusing unknown ones.
class TableReader {
  public:
    /// `prefix` is the name keys are documented under ("flow", "fibers.list"); `where` is what
    /// messages call this table ("flow", "fibers.list[2]").
    TableReader(const toml::table& table, std::string prefix, std::string where)
        : m_table(table), m_prefix(std::move(prefix)), m_where(std::move(where)) {
        for (const auto& [name, node] : table) {
            const std::string full = m_prefix + "." + std::string(name.str());
            const bool known = std::any_of(config_keys().begin(), config_keys().end(),
                                           [&](const KeyInfo& k) { return k.name == full; });
            if (!known) {
                std::string message =
                    "unknown key '" + m_where + "." + std::string(name.str()) + "'";
                const std::string hint = closest_key(full);
                if (!hint.empty()) {
                    message += " (did you mean '" + hint + "'?)";
                }
                throw InputError(message);
            }
        }
    }

    std::string key(std::string_view name) const { return m_prefix + "." + std::string(name); }
    std::string where(std::string_view name) const { return m_where + "." + std::string(name); }
    const toml::node* find(std::string_view name) const { return m_table.get(name); }

    void real(std::string_view name, double& out) const {
        if (const toml::node* n = find(name)) {
            out = as_real(where(name), *n);
        }
    }
    void integer(std::string_view name, int& out) const {
        if (const toml::node* n = find(name)) {
            const long long v = as_integer(where(name), *n);
            if (v < INT_MIN || v > INT_MAX) {
                out_of_range(key(name), std::to_string(v));
            }
            out = static_cast<int>(v);
        }
    }
    void boolean(std::string_view name, bool& out) const {
        if (const toml::node* n = find(name)) {
            if (const auto* b = n->as_boolean()) {
                out = b->get();
            } else {
                wrong_type(where(name), "a boolean (true or false)", *n);
            }
        }
    }
    void string(std::string_view name, std::string& out) const {
        if (const toml::node* n = find(name)) {
            if (const auto* s = n->as_string()) {
                out = s->get();
            } else {
                wrong_type(where(name), "a string", *n);
            }
        }
    }
    /// A choice between named alternatives, parsed to its enum here and nowhere else.
    template <typename Enum> void choice(std::string_view name, Enum& out) const {
        std::string text;
        string(name, text);
        if (find(name) != nullptr) {
            out = parse_choice<Enum>(key(name), text);
        }
    }
    void real3(std::string_view name, std::array<double, 3>& out) const {
        if (const toml::node* n = find(name)) {
            out = as_real3(where(name), *n);
        }
    }
    void int3(std::string_view name, std::array<int, 3>& out) const {
        if (const toml::node* n = find(name)) {
            const auto* arr = n->as_array();
            if (arr == nullptr || arr->size() != 3 ||
                !std::all_of(arr->begin(), arr->end(),
                             [](const toml::node& item) { return item.is_integer(); })) {
                wrong_type(where(name), "an array of 3 integers", *n);
            }
            std::size_t d = 0;
            for (const toml::node& item : *arr) {
                const long long v = as_integer(where(name), item);
                if (v < INT_MIN || v > INT_MAX) {
                    out_of_range(key(name), show(*n));
                }
                out[d++] = static_cast<int>(v);
            }
        }
    }

  private:
    const toml::table& m_table;
    std::string m_prefix;
    std::string m_where;
};

const toml::table* section(const toml::table& root, std::string_view name) {
    const toml::node* node = root.get(name);
    if (node == nullptr) {
        return nullptr;
    }
    if (const auto* table = node->as_table()) {
        return table;
    }
    throw InputError("'" + std::string(name) + "' must be a table ([" + std::string(name) +
                     "]), got " + show(*node));
}

FiberSpec read_fiber_spec(const toml::node& node, std::size_t index) {
    const std::string where = "fibers.list[" + std::to_string(index) + "]";
    const auto* table = node.as_table();
    if (table == nullptr) {
        wrong_type(where, "a table with center and direction", node);
    }
    const TableReader r(*table, "fibers.list", where);
    FiberSpec spec;
    if (r.find("center") == nullptr || r.find("direction") == nullptr) {
        throw InputError(where + " needs both center and direction");
    }
    r.real3("center", spec.center);
    r.real3("direction", spec.direction);
    r.string("shape", spec.shape);
    r.real("curvature", spec.curvature);
    return spec;
}

// ---------------------------------------------------------------------------------------------
// The key table: every input key once, with its unit, range, meaning, where it lives in
// Parameters, how it is read, range-checked and written, and its default. config_keys(),
// read_parameters, validate, to_toml and the docs/input.md test all walk it.

/// One input key.
struct KeySpec {
    KeySpec(std::string name_, std::string unit_, std::string range_, std::string meaning_,
            std::string default_text_ = {})
        : name(std::move(name_)), unit(std::move(unit_)), range(std::move(range_)),
          meaning(std::move(meaning_)), default_text(std::move(default_text_)) {}

    std::string name; ///< "section.key"
    std::string unit;
    std::string range; ///< as the error messages state it (and docs/input.md)
    std::string meaning;
    /// Reads the key `leaf` of its section's table into p (type-checked; nothing when absent).
    /// nullptr: read by hand (fibers.list).
    void (*read)(const TableReader& table, std::string_view leaf, Parameters& p) = nullptr;
    /// The value as config.toml spells it. nullptr: written by hand (fibers.list entries).
    std::string (*write)(const Parameters& p) = nullptr;
    /// The text of the value when this key alone is out of range, nullopt when it is fine.
    /// nullptr: no check of its own (choices are checked when read; the rest in validate).
    std::optional<std::string> (*check)(const Parameters& p) = nullptr;
    std::string default_text; ///< the default as docs/input.md states it (empty: write()'s)
};

bool positive(double v) {
    return std::isfinite(v) && v > 0.0;
}
bool non_negative(double v) {
    return std::isfinite(v) && v >= 0.0;
}
bool below_0_6(double v) {
    return non_negative(v) && v < 0.6;
}
bool above_1(double v) {
    return std::isfinite(v) && v > 1.0;
}
bool up_to_0_75(double v) {
    return non_negative(v) && v <= 0.75;
}
bool up_to_half_pi(double v) {
    return positive(v) && v <= 0.5 * std::numbers::pi;
}
bool below_0_25(double v) {
    return positive(v) && v < 0.25;
}
bool up_to_1(double v) {
    return positive(v) && v <= 1.0;
}

/// A key whose value is `(p.*section).*member`.
template <auto section, auto member> auto& field(Parameters& p) {
    return (p.*section).*member;
}
template <auto section, auto member> const auto& field(const Parameters& p) {
    return (p.*section).*member;
}

template <auto section, auto member, bool (*ok)(double)>
KeySpec real_key(std::string name, std::string unit, std::string range, std::string meaning) {
    KeySpec k{std::move(name), std::move(unit), std::move(range), std::move(meaning)};
    k.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.real(leaf, field<section, member>(p));
    };
    k.write = [](const Parameters& p) { return format_real(field<section, member>(p)); };
    k.check = [](const Parameters& p) -> std::optional<std::string> {
        const double v = field<section, member>(p);
        return ok(v) ? std::nullopt : std::optional(message_number(v));
    };
    return k;
}

template <auto section, auto member> KeySpec bool_key(std::string name, std::string meaning) {
    KeySpec k{std::move(name), "-", "true or false", std::move(meaning)};
    k.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.boolean(leaf, field<section, member>(p));
    };
    k.write = [](const Parameters& p) {
        return std::string(field<section, member>(p) ? "true" : "false");
    };
    return k;
}

/// "a" or "b", "a", "b" or "c": the spellings of a choice as messages and docs give them.
template <typename Enum> std::string choice_range() {
    const auto& names = Choices<Enum>::names;
    std::string text;
    for (std::size_t i = 0; i < names.size(); ++i) {
        text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + quoted(names[i]);
    }
    return text;
}

template <auto section, auto member> KeySpec choice_key(std::string name, std::string meaning) {
    using Enum = std::remove_cvref_t<decltype(field<section, member>(std::declval<Parameters&>()))>;
    KeySpec k{std::move(name), "-", choice_range<Enum>(), std::move(meaning)};
    k.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.choice(leaf, field<section, member>(p));
    };
    k.write = [](const Parameters& p) { return quoted(choice_name(field<section, member>(p))); };
    return k;
}

std::string escape_string(const std::string& s);

std::vector<KeySpec> make_key_specs() {
    constexpr auto flow = &Parameters::flow;
    constexpr auto time = &Parameters::time;
    constexpr auto fibers = &Parameters::fibers;
    constexpr auto contact = &Parameters::contact;
    constexpr auto lubrication = &Parameters::lubrication;
    constexpr auto coupling = &Parameters::coupling;
    constexpr auto walls = &Parameters::walls;
    constexpr auto output = &Parameters::output;
    constexpr auto limits = &Parameters::limits;

    std::vector<KeySpec> keys;
    keys.push_back(real_key<flow, &FlowParams::reynolds, positive>(
        "flow.reynolds", "-", "> 0", "Reynolds number Re = rho gamma_dot L^2 / eta"));
    keys.push_back(choice_key<flow, &FlowParams::initial_flow>(
        "flow.initial",
        "initial flow: linear Couette profile, or rest with the walls moving from t = 0+"));

    KeySpec size{"domain.size", "L", "3 numbers > 0", "box Lx, Ly, Lz (walls at y = 0 and y = Ly)"};
    size.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.real3(leaf, p.domain.size);
    };
    size.write = [](const Parameters& p) { return show(p.domain.size); };
    size.check = [](const Parameters& p) -> std::optional<std::string> {
        const auto& s = p.domain.size;
        return std::all_of(s.begin(), s.end(), positive) ? std::nullopt : std::optional(show(s));
    };
    keys.push_back(size);
    KeySpec cells{"domain.cells", "-", "3 integers >= 2",
                  "cells nx, ny, nz; Lx/nx = Ly/ny = Lz/nz"};
    cells.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.int3(leaf, p.domain.cells);
    };
    cells.write = [](const Parameters& p) { return show(p.domain.cells); };
    cells.check = [](const Parameters& p) -> std::optional<std::string> {
        const auto& c = p.domain.cells;
        return std::all_of(c.begin(), c.end(), [](int n) { return n >= 2; })
                   ? std::nullopt
                   : std::optional(show(c));
    };
    keys.push_back(cells);

    keys.push_back(real_key<time, &TimeParams::dt, positive>(
        "time.dt", "1/gamma_dot", "> 0 and <= the flow solver's stable limit", "time step"));
    keys.push_back(real_key<time, &TimeParams::strain, positive>(
        "time.strain", "-", "> 0", "total strain gamma_dot t of the run"));
    KeySpec from{"time.average_from", "-", "in [0, time.strain)",
                 "strain where the averaging window starts (default: time.strain / 2)"};
    from.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        if (const toml::node* n = r.find(leaf)) {
            p.time.average_from = as_real(r.where(leaf), *n);
        }
    };
    from.write = [](const Parameters& p) { return format_real(p.time.averaging_start()); };
    from.check = [](const Parameters& p) -> std::optional<std::string> {
        const double a = p.time.averaging_start();
        return std::isfinite(a) && a >= 0.0 && a < p.time.strain ? std::nullopt
                                                                 : std::optional(message_number(a));
    };
    from.default_text = "time.strain / 2";
    keys.push_back(from);

    keys.push_back(real_key<fibers, &FiberParams::volume_fraction, below_0_6>(
        "fibers.volume_fraction", "-", "in [0, 0.6)",
        "phi = n (pi/4) (d/L)^2 / V of the placed fibers; 0 = no fibers"));
    keys.push_back(real_key<fibers, &FiberParams::aspect_ratio, above_1>("fibers.aspect_ratio", "-",
                                                                         "> 1", "AR = L/d"));
    KeySpec points{"fibers.points", "-", "an integer in [3, 10000]",
                   "Lagrangian points per fiber N_p"};
    points.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.integer(leaf, p.fibers.points);
    };
    points.write = [](const Parameters& p) { return std::to_string(p.fibers.points); };
    points.check = [](const Parameters& p) -> std::optional<std::string> {
        const int n = p.fibers.points;
        return n >= 3 && n <= 10000 ? std::nullopt : std::optional(std::to_string(n));
    };
    keys.push_back(points);
    keys.push_back(real_key<fibers, &FiberParams::bending_rigidity, positive>(
        "fibers.bending_rigidity", "-", "> 0", "B~ = EI / (eta gamma_dot L^4)"));
    keys.push_back(real_key<fibers, &FiberParams::rotational_coupling, up_to_0_75>(
        "fibers.rotational_coupling", "-", "in [0, 0.75]",
        "> 0: rigid fibers flip in Jeffery orbits (implicit coupling: as Jeffery's rod of "
        "Cox's equivalent aspect ratio; explicit: the share beta of a segment's rotational "
        "slip removed per step); 0 = fibers rotate as material lines (docs/fibers.md)"));
    keys.push_back(choice_key<fibers, &FiberParams::placement>(
        "fibers.placement", "placement at fibers.volume_fraction: nearly flow-aligned on a "
                            "jittered lattice, or random sequential addition within "
                            "fibers.orientation_spread of x"));
    keys.push_back(real_key<fibers, &FiberParams::orientation_spread, up_to_half_pi>(
        "fibers.orientation_spread", "rad", "in (0, pi/2]",
        "half-angle of the cone of directions about x of fibers.placement = \"random\""));
    KeySpec seed{"fibers.seed", "-", "an integer >= 0", "random placement seed"};
    seed.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        if (const toml::node* n = r.find(leaf)) {
            const long long value = as_integer(r.where(leaf), *n);
            if (value < 0) {
                out_of_range(r.key(leaf), std::to_string(value));
            }
            p.fibers.seed = static_cast<std::uint64_t>(value);
        }
    };
    seed.write = [](const Parameters& p) { return std::to_string(p.fibers.seed); };
    keys.push_back(seed);
    KeySpec list{"fibers.list", "-", "an array of tables",
                 "explicit fibers, replacing placement at fibers.volume_fraction"};
    list.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        if (const toml::node* n = r.find(leaf)) {
            const auto* arr = n->as_array();
            if (arr == nullptr) {
                wrong_type(r.where(leaf), "an array of tables ([[fibers.list]])", *n);
            }
            p.fibers.list.clear();
            std::size_t i = 0;
            for (const toml::node& item : *arr) {
                p.fibers.list.push_back(read_fiber_spec(item, i++));
            }
        }
    };
    list.default_text = "[]";
    keys.push_back(list);
    keys.push_back({"fibers.list.center", "L", "3 numbers, inside the box",
                    "centre of mass of an explicit fiber", "required"});
    keys.push_back({"fibers.list.direction", "-", "3 numbers, not all zero",
                    "end-to-end direction of an explicit fiber (normalised)", "required"});
    keys.push_back({"fibers.list.shape", "-", "\"straight\" or \"arc\"",
                    "shape of an explicit fiber", "\"straight\""});
    keys.push_back({"fibers.list.curvature", "1/L", "in [0, 6.28) (below 2 pi)",
                    "curvature of an \"arc\" fiber", "0.0"});

    keys.push_back(real_key<contact, &ContactParams::shear_rate, positive>(
        "contact.shear_rate", "-", "> 0",
        "dimensionless shear rate Gamma = 6 pi eta d^2 gamma_dot / F0"));
    keys.push_back(real_key<contact, &ContactParams::load_scale, positive>(
        "contact.load_scale", "-", "> 0",
        "factor c on the friction load scale: F0 = c 6 pi eta d^2 gamma_dot / Gamma (the "
        "paper's unit of F0 is ambiguous; only c / Gamma enters)"));
    keys.push_back(real_key<contact, &ContactParams::roughness, below_0_25>(
        "contact.roughness", "-", "in (0, 0.25)", "asperity height eps_r = h_r / d"));
    keys.push_back(choice_key<contact, &ContactParams::friction_law>(
        "contact.friction",
        "friction law: Brizmer's load-dependent mu, a constant mu, or frictionless"));
    keys.push_back(real_key<contact, &ContactParams::friction_coefficient, non_negative>(
        "contact.friction_coefficient", "-", ">= 0", "mu when contact.friction = \"constant\""));
    KeySpec stiffness{"contact.stiffness", "-", "a number > 0 or \"paper\"",
                      "Hertz scale K: F_n = K 6 pi eta d^2 gamma_dot (|delta|/h_r)^1.5; \"paper\": "
                      "F_n = F0 (|delta|/L)^1.5"};
    stiffness.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        const toml::node* n = r.find(leaf);
        if (n == nullptr) {
            return;
        }
        if (const auto* s = n->as_string()) {
            if (s->get() != choice_name(ContactStiffness::paper)) {
                out_of_range(r.key(leaf), show(*n));
            }
            p.contact.stiffness_law = ContactStiffness::paper;
        } else if (n->is_integer() || n->is_floating_point()) {
            p.contact.stiffness_law = ContactStiffness::rate_independent;
            p.contact.stiffness = as_real(r.where(leaf), *n);
        } else {
            wrong_type(r.where(leaf), "a number or \"paper\"", *n);
        }
    };
    stiffness.write = [](const Parameters& p) {
        return p.contact.stiffness_law == ContactStiffness::paper
                   ? quoted(choice_name(ContactStiffness::paper))
                   : format_real(p.contact.stiffness);
    };
    stiffness.check = [](const Parameters& p) -> std::optional<std::string> {
        const ContactParams& c = p.contact;
        return c.stiffness_law == ContactStiffness::paper || positive(c.stiffness)
                   ? std::nullopt
                   : std::optional(message_number(c.stiffness));
    };
    keys.push_back(stiffness);
    keys.push_back(real_key<contact, &ContactParams::tangential_stiffness, positive>(
        "contact.tangential_stiffness", "-", "> 0", "friction spring stiffness ratio k_t / k_n"));

    keys.push_back(bool_key<lubrication, &LubricationParams::enabled>(
        "lubrication.enabled", "lubrication correction on or off"));
    keys.push_back(choice_key<lubrication, &LubricationParams::prefactor_set>(
        "lubrication.prefactors",
        "the seed paper's lubrication prefactors, or the theoretical ones"));

    keys.push_back(choice_key<coupling, &CouplingParams::scheme>(
        "coupling.scheme", "fiber-fluid coupling: converged no-slip (implicit), or the seed "
                           "paper's direct forcing F = (U - U_ib)/dt, whose loads depend on dt"));
    KeySpec substeps{"coupling.substeps", "-",
                     "an integer in [1, 16]; above 1 only with coupling.scheme = \"implicit\"",
                     "fiber sub-steps per flow step, each with its own interactions (the "
                     "contacts' time step is time.dt / substeps)"};
    substeps.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.integer(leaf, p.coupling.substeps);
    };
    substeps.write = [](const Parameters& p) { return std::to_string(p.coupling.substeps); };
    substeps.check = [](const Parameters& p) -> std::optional<std::string> {
        const int m = p.coupling.substeps;
        const bool ok =
            m >= 1 && m <= 16 && (m == 1 || p.coupling.scheme == CouplingScheme::implicit);
        return ok ? std::nullopt : std::optional(std::to_string(m));
    };
    keys.push_back(substeps);

    keys.push_back(real_key<walls, &WallParams::strength, non_negative>(
        "walls.strength", "eta gamma_dot L^3", ">= 0", "Morse wall repulsion strength D_e"));
    keys.push_back(real_key<walls, &WallParams::range, positive>(
        "walls.range", "L", "> 0", "Morse wall repulsion range 1/beta"));
    KeySpec cutoff = real_key<walls, &WallParams::cutoff, positive>(
        "walls.cutoff", "L", "> 0 and < Ly/2",
        "distance from a wall beyond which it does not push");
    cutoff.check = nullptr; // against the box, in validate
    keys.push_back(cutoff);

    keys.push_back(real_key<output, &OutputParams::every, positive>(
        "output.every", "strain", "> 0", "interval of timeseries.csv rows"));
    keys.push_back(bool_key<output, &OutputParams::trajectories>("output.trajectories",
                                                                 "write trajectories.csv"));
    keys.push_back(real_key<output, &OutputParams::snapshot_every, non_negative>(
        "output.snapshot_every", "strain", ">= 0", "fiber VTK snapshots interval; 0 = off"));
    keys.push_back(real_key<output, &OutputParams::flow_snapshot_every, non_negative>(
        "output.flow_snapshot_every", "strain", ">= 0",
        "flow HDF5/XDMF snapshots interval; 0 = off"));
    keys.push_back(real_key<output, &OutputParams::checkpoint_every, non_negative>(
        "output.checkpoint_every", "strain", ">= 0", "checkpoint interval; 0 = off"));
    keys.push_back(real_key<output, &OutputParams::checkpoint_wall, non_negative>(
        "output.checkpoint_wall", "minutes", ">= 0", "checkpoint wall-clock interval; 0 = off"));

    keys.push_back(real_key<limits, &LimitParams::cfl, up_to_1>(
        "limits.cfl", "-", "in (0, 1]", "largest advective CFL number before the run stops"));
    keys.push_back(real_key<limits, &LimitParams::max_stretch, positive>(
        "limits.max_stretch", "-", "> 0", "largest relative fiber segment stretch"));
    keys.push_back(real_key<limits, &LimitParams::max_overlap, positive>(
        "limits.max_overlap", "d", "> 0", "largest fiber surface overlap"));
    keys.push_back(real_key<limits, &LimitParams::max_slip, positive>(
        "limits.max_slip", "gamma_dot L", "> 0",
        "largest root-mean-square no-slip residual of the coupling at an output"));

    KeySpec start_from{
        "start.from", "-", "a path, or \"\" (none)",
        "warm start: the fluid, fibers and friction springs of another run's checkpoint "
        "(its run directory, checkpoint directory or file; relative to the working "
        "directory) instead of flow.initial and the placement; same box, grid, fiber "
        "count and points; the clock starts at 0"};
    start_from.read = [](const TableReader& r, std::string_view leaf, Parameters& p) {
        r.string(leaf, p.start.from);
    };
    start_from.write = [](const Parameters& p) { return escape_string(p.start.from); };
    keys.push_back(start_from);

    const Parameters defaults;
    for (KeySpec& k : keys) {
        if (k.default_text.empty() && k.write != nullptr) {
            k.default_text = k.write(defaults);
        }
    }
    return keys;
}

const std::vector<KeySpec>& key_specs() {
    static const std::vector<KeySpec> keys = make_key_specs();
    return keys;
}

const KeySpec& key_spec(std::string_view name) {
    for (const KeySpec& k : key_specs()) {
        if (k.name == name) {
            return k;
        }
    }
    throw std::logic_error("fibershear: no key " + std::string(name));
}

/// The section of a key ("fibers" for "fibers.list"), and its name within it.
std::pair<std::string_view, std::string_view> split_key(std::string_view name) {
    const std::size_t dot = name.find('.');
    return {name.substr(0, dot), name.substr(dot + 1)};
}

void read_parameters(const toml::table& root, Parameters& p) {
    for (const auto& [name, node] : root) {
        const std::string_view s = name.str();
        if (std::find(k_sections.begin(), k_sections.end(), s) == k_sections.end()) {
            if (!node.is_table() && !node.is_array_of_tables()) {
                // A key above every section: name the section it belongs to.
                std::string message = "key '" + std::string(s) + "' outside any section";
                for (const KeyInfo& k : config_keys()) {
                    const std::string_view full = k.name;
                    if (full.size() > s.size() && full.substr(full.size() - s.size()) == s &&
                        full[full.size() - s.size() - 1] == '.') {
                        const std::string_view sec = full.substr(0, full.size() - s.size() - 1);
                        message += " (did you mean '" + std::string(full) + "', that is `" +
                                   std::string(s) + "` under [" + std::string(sec) + "]?)";
                        throw InputError(message);
                    }
                }
                const std::string hint = closest_key(s);
                if (!hint.empty()) {
                    message += " (did you mean '" + hint + "'?)";
                }
                throw InputError(message);
            }
            std::string message = "unknown section '" + std::string(s) + "'";
            const std::string hint = closest_key(s);
            if (!hint.empty()) {
                message += " (did you mean '" + hint + "'?)";
            }
            throw InputError(message);
        }
    }
    for (std::string_view name : k_sections) {
        const toml::table* t = section(root, name);
        if (t == nullptr) {
            continue;
        }
        const TableReader r(*t, std::string(name), std::string(name));
        for (const KeySpec& k : key_specs()) {
            const auto [sec, leaf] = split_key(k.name);
            if (sec == name && k.read != nullptr) {
                k.read(r, leaf, p);
            }
        }
    }
}

/// Refuses a byte outside 7-bit ASCII anywhere but in a comment, before toml++ sees the text:
/// toml++ 3.3.0 has undefined behaviour on some code points (upstream issues 190 and 295), and
/// no key or value of a case needs anything but ASCII. Strings ("...", '...', and the
/// multi-line forms) are tracked so that a '#' inside one does not start a comment.
void require_ascii(std::string_view text, std::string_view source) {
    enum class State { normal, basic, literal, multi_basic, multi_literal, comment };
    State state = State::normal;
    long line = 1;
    long column = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        ++column;
        const auto next = [&](std::string_view s) { return text.substr(i, s.size()) == s; };
        if (static_cast<unsigned char>(c) > 0x7f && state != State::comment) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "0x%02x",
                          static_cast<unsigned>(static_cast<unsigned char>(c)));
            std::ostringstream os;
            os << source << ":" << line << ":" << column << ": invalid TOML: non-ASCII byte " << hex
               << " outside a comment (a case file is ASCII except in its comments)";
            throw InputError(os.str());
        }
        if (c == '\n') {
            ++line;
            column = 0;
            if (state == State::comment || state == State::basic || state == State::literal) {
                state = State::normal; // a one-line string cannot span lines: toml++ reports it
            }
            continue;
        }
        switch (state) {
        case State::normal:
            if (c == '#') {
                state = State::comment;
            } else if (next("\"\"\"")) {
                state = State::multi_basic;
                i += 2;
                column += 2;
            } else if (next("'''")) {
                state = State::multi_literal;
                i += 2;
                column += 2;
            } else if (c == '"') {
                state = State::basic;
            } else if (c == '\'') {
                state = State::literal;
            }
            break;
        case State::basic:
        case State::multi_basic:
            if (c == '\\') {
                if (i + 1 < text.size() && text[i + 1] != '\n') {
                    ++i;
                    ++column;
                }
            } else if (state == State::basic && c == '"') {
                state = State::normal;
            } else if (state == State::multi_basic && next("\"\"\"")) {
                state = State::normal;
                i += 2;
                column += 2;
            }
            break;
        case State::literal:
            if (c == '\'') {
                state = State::normal;
            }
            break;
        case State::multi_literal:
            if (next("'''")) {
                state = State::normal;
                i += 2;
                column += 2;
            }
            break;
        case State::comment:
            break;
        }
    }
}

/// Parses an override's value as a TOML value; anything that is not one (a bare word such as
/// `constant` or `load-dependent`) is taken as a string.
toml::table parse_override_value(const std::string& value) {
    require_ascii(value, "--set");
    try {
        toml::table t = toml::parse("value = " + value);
        if (t.size() == 1 && t.contains("value")) {
            return t;
        }
    } catch (const toml::parse_error&) {
        // Not TOML: a bare string, handled below.
    }
    toml::table t;
    t.insert("value", value);
    return t;
}

void apply_override(toml::table& root, const std::string& text) {
    const Override o = parse_override(text);
    const std::size_t dot = o.key.find('.');
    const std::string sec = o.key.substr(0, dot);
    const std::string name = o.key.substr(dot + 1);
    toml::node* node = root.get(sec);
    if (node == nullptr) {
        root.insert(sec, toml::table{});
        node = root.get(sec);
    }
    toml::table* table = node->as_table();
    if (table == nullptr) {
        throw InputError("--set " + text + ": '" + sec + "' is not a table");
    }
    toml::table parsed = parse_override_value(o.value);
    table->insert_or_assign(name, std::move(*parsed.get("value")));
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) {
        row[j] = j;
    }
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t above = row[j];
            row[j] =
                std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string escape_string(const std::string& s) {
    std::string out = "\"";
    for (const char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
            out += buf;
        } else {
            out += c;
        }
    }
    return out + "\"";
}

nlohmann::json node_to_json(const toml::node& node) {
    if (const auto* t = node.as_table()) {
        nlohmann::json out = nlohmann::json::object();
        for (const auto& [key, value] : *t) {
            out[std::string(key.str())] = node_to_json(value);
        }
        return out;
    }
    if (const auto* a = node.as_array()) {
        nlohmann::json out = nlohmann::json::array();
        for (const toml::node& value : *a) {
            out.push_back(node_to_json(value));
        }
        return out;
    }
    if (const auto* v = node.as_floating_point()) {
        return v->get();
    }
    if (const auto* v = node.as_integer()) {
        return v->get();
    }
    if (const auto* v = node.as_boolean()) {
        return v->get();
    }
    if (const auto* v = node.as_string()) {
        return v->get();
    }
    return show(node);
}

} // namespace

const std::vector<KeyInfo>& config_keys() {
    static const std::vector<KeyInfo> keys = [] {
        std::vector<KeyInfo> out;
        for (const KeySpec& k : key_specs()) {
            out.push_back({k.name, k.unit, k.range, k.meaning, k.default_text});
        }
        return out;
    }();
    return keys;
}

std::string closest_key(std::string_view key) {
    std::string best;
    std::size_t best_distance = std::string::npos;
    auto consider = [&](std::string_view candidate) {
        const std::size_t d = edit_distance(key, candidate);
        if (d < best_distance) {
            best_distance = d;
            best = std::string(candidate);
        }
    };
    for (const KeyInfo& info : config_keys()) {
        consider(info.name);
    }
    for (std::string_view s : k_sections) {
        consider(s);
    }
    // Further than a third of the name away is a guess, not a typo.
    if (best_distance == 0 || best_distance * 3 > std::max<std::size_t>(key.size(), 3)) {
        return {};
    }
    return best;
}

Override parse_override(std::string_view text) {
    const std::size_t eq = text.find('=');
    if (eq == std::string_view::npos) {
        throw InputError("--set " + std::string(text) + ": expected section.key=value");
    }
    Override o{std::string(text.substr(0, eq)), std::string(text.substr(eq + 1))};
    auto trim = [](std::string& s) {
        const auto first = s.find_first_not_of(" \t");
        const auto last = s.find_last_not_of(" \t");
        s = first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
    };
    trim(o.key);
    trim(o.value);
    const std::size_t dot = o.key.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == o.key.size() ||
        o.key.find('.', dot + 1) != std::string::npos) {
        throw InputError("--set " + std::string(text) + ": the key must be section.key");
    }
    return o;
}

Parameters parse_config(std::string_view toml_text, const std::vector<std::string>& overrides,
                        std::string_view source) {
    require_ascii(toml_text, source);
    toml::table root;
    try {
        root = toml::parse(toml_text, source);
    } catch (const toml::parse_error& e) {
        std::ostringstream os;
        os << source << ":" << e.source().begin.line << ":" << e.source().begin.column
           << ": invalid TOML: " << e.description();
        throw InputError(os.str());
    }
    for (const std::string& o : overrides) {
        apply_override(root, o);
    }
    Parameters p;
    read_parameters(root, p);
    if (!p.time.average_from) {
        p.time.average_from = 0.5 * p.time.strain;
    }
    validate(p);
    return p;
}

std::string_view default_case_toml() {
    return R"(# The built-in default case: a small sheared suspension.
[domain]
size = [2.0, 2.0, 2.0]
cells = [32, 32, 32]

[time]
dt = 1e-4
strain = 3.0

[fibers]
volume_fraction = 0.1
aspect_ratio = 16
placement = "random"

[output]
every = 0.05
)";
}

Parameters load_config(const std::optional<std::filesystem::path>& file,
                       const std::vector<std::string>& overrides) {
    if (!file) {
        return parse_config(default_case_toml(), overrides, "built-in default case");
    }
    const std::optional<std::string> text = read_whole_file(*file);
    if (!text) {
        throw InputError("cannot read the case file '" + file->string() + "'");
    }
    return parse_config(*text, overrides, file->string());
}

double stable_dt_limit(const DomainParams& domain, double cfl_limit) {
    return advective_dt_limit(domain.spacing(), domain.size[1], cfl_limit);
}

void validate(const Parameters& p) {
    // Each key's own range, in table order, then what involves several keys.
    for (const KeySpec& k : key_specs()) {
        if (k.check != nullptr) {
            if (const std::optional<std::string> value = k.check(p)) {
                out_of_range(k.name, *value);
            }
        }
    }

    const auto& size = p.domain.size;
    const auto& cells = p.domain.cells;
    // 1e9 cells is 8 GB per field, beyond any machine this runs on; the bound also keeps every
    // cell index within int.
    if (static_cast<double>(cells[0]) * cells[1] * cells[2] > 1e9) {
        throw InputError("domain.cells = " + show(cells) + ": at most 1e9 cells in all");
    }
    if (!std::isfinite(size[0] * size[1] * size[2])) {
        throw InputError("domain.size = " + show(size) + ": the box volume is not finite");
    }
    const std::array<double, 3> spacing{size[0] / cells[0], size[1] / cells[1], size[2] / cells[2]};
    for (int d = 1; d < 3; ++d) {
        if (std::abs(spacing[d] - spacing[0]) > 1e-12 * spacing[0]) {
            throw InputError("domain.size = " + show(size) + " and domain.cells = " + show(cells) +
                             ": the grid spacing must be the same in every "
                             "direction to 1e-12 relative (Lx/nx = " +
                             format_real(spacing[0]) + ", Ly/ny = " + format_real(spacing[1]) +
                             ", Lz/nz = " + format_real(spacing[2]) + ")");
        }
    }

    const double dt_max = stable_dt_limit(p.domain, p.limits.cfl);
    if (p.time.dt > dt_max) {
        throw InputError(
            "time.dt = " + format_real(p.time.dt) + ": must be <= " + format_real(dt_max) +
            ", the flow solver's stable limit at limits.cfl = " + format_real(p.limits.cfl) +
            " for this grid");
    }

    const FiberParams& f = p.fibers;
    // n = phi V / ((pi/4) r_p^2), bounded before anything rounds it to an integer.
    const double requested = f.volume_fraction * p.domain.volume() / f.section();
    if (!(requested <= 1e7)) {
        throw InputError("fibers.volume_fraction = " + format_real(f.volume_fraction) +
                         " in a box of " + format_real(p.domain.volume()) + " L^3 asks for " +
                         format_real(requested) + " fibers: at most 1e7");
    }
    if (!f.list.empty() && f.volume_fraction > 0.0) {
        throw InputError("fibers.list (" + std::to_string(f.list.size()) +
                         " fibers) and fibers.volume_fraction = " + format_real(f.volume_fraction) +
                         " > 0 are exclusive: give explicit fibers or a volume fraction");
    }
    for (std::size_t i = 0; i < f.list.size(); ++i) {
        const FiberSpec& s = f.list[i];
        const std::string where = "fibers.list[" + std::to_string(i) + "].";
        const bool inside = std::isfinite(s.center[0]) && std::isfinite(s.center[2]) &&
                            s.center[0] >= 0.0 && s.center[0] < size[0] && s.center[1] > 0.0 &&
                            s.center[1] < size[1] && s.center[2] >= 0.0 && s.center[2] < size[2];
        if (!inside) {
            throw InputError(where + "center = " + show(s.center) + ": must be " +
                             std::string(key_info("fibers.list.center").range) + " " + show(size));
        }
        const double norm = std::hypot(s.direction[0], s.direction[1], s.direction[2]);
        if (!std::isfinite(norm) || norm == 0.0) {
            throw InputError(where + "direction = " + show(s.direction) + ": must be " +
                             std::string(key_info("fibers.list.direction").range));
        }
        // A straight fiber must not cross a wall: its ends lie at +-1/2 along the direction.
        const double half_height = 0.5 * std::abs(s.direction[1]) / norm;
        if (s.shape == "straight" &&
            (s.center[1] - half_height <= 0.0 || s.center[1] + half_height >= size[1])) {
            throw InputError(
                where + "center = " + show(s.center) + ", direction = " + show(s.direction) +
                ": the fiber crosses a wall (y ends " + format_real(s.center[1] - half_height) +
                " and " + format_real(s.center[1] + half_height) + ", walls at 0 and " +
                format_real(size[1]) + ")");
        }
        if (s.shape != "straight" && s.shape != "arc") {
            throw InputError(where + "shape = \"" + s.shape + "\": must be " +
                             std::string(key_info("fibers.list.shape").range));
        }
        if (!(std::isfinite(s.curvature) && s.curvature >= 0.0 &&
              s.curvature < 2.0 * std::numbers::pi)) {
            throw InputError(where + "curvature = " + format_real(s.curvature) + ": must be " +
                             std::string(key_info("fibers.list.curvature").range));
        }
    }

    if (!(positive(p.walls.cutoff) && p.walls.cutoff < 0.5 * size[1])) {
        throw InputError("walls.cutoff = " + format_real(p.walls.cutoff) + ": must be " +
                         std::string(key_info("walls.cutoff").range) + " = " +
                         format_real(0.5 * size[1]));
    }
}

std::string format_real(double value) {
    char buf[64];
    const auto result = std::to_chars(buf, buf + sizeof buf, value);
    std::string text(buf, result.ptr);
    if (!std::isfinite(value)) {
        return value != value ? "nan" : (value > 0 ? "inf" : "-inf");
    }
    if (text.find_first_of(".eE") == std::string::npos) {
        text += ".0";
    }
    return text;
}

std::string to_toml(const Parameters& p) {
    std::ostringstream os;
    auto line = [&os](const KeySpec& k, std::string_view leaf, const std::string& value) {
        os << leaf << " = " << value << "  # " << k.meaning;
        if (k.unit != "-") {
            os << " [" << k.unit << "]";
        }
        os << "\n";
    };
    os << "# fibershear resolved configuration: every key, defaults spelled out.\n"
          "# Units: length L (fiber length), time 1/gamma_dot. See docs/input.md.\n";
    std::string_view current;
    for (const KeySpec& k : key_specs()) {
        const auto [sec, leaf] = split_key(k.name);
        if (sec != current) {
            os << "\n[" << sec << "]\n";
            current = sec;
        }
        if (k.write != nullptr) {
            line(k, leaf, k.write(p));
        } else if (k.name == "fibers.list") {
            // The last key of [fibers]: its entries close the section.
            if (p.fibers.list.empty()) {
                line(k, leaf, "[]");
            }
            for (const FiberSpec& f : p.fibers.list) {
                os << "\n[[fibers.list]]\n";
                line(key_spec("fibers.list.center"), "center", show(f.center));
                line(key_spec("fibers.list.direction"), "direction", show(f.direction));
                line(key_spec("fibers.list.shape"), "shape", escape_string(f.shape));
                line(key_spec("fibers.list.curvature"), "curvature", format_real(f.curvature));
            }
        }
    }
    return os.str();
}

nlohmann::json to_json(const Parameters& p) {
    return node_to_json(toml::parse(to_toml(p)));
}

long requested_fiber_count(const Parameters& p) {
    if (!p.fibers.list.empty()) {
        return static_cast<long>(p.fibers.list.size());
    }
    return p.fibers.count_for(p.domain.volume());
}

} // namespace fibershear
