#include "io/Config.hpp"

#include "core/Error.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <climits>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

namespace fibershear {

namespace {

constexpr std::array<std::string_view, 10> k_sections{
    "flow", "domain", "time", "fibers", "coupling", "contact", "lubrication", "walls", "output",
    "limits"};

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
    std::ostringstream os;
    node.visit([&os](const auto& value) { os << value; });
    std::string text = os.str();
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
}

std::string show(const std::array<double, 3>& v) {
    std::ostringstream os;
    os << '[' << format_real(v[0]) << ", " << format_real(v[1]) << ", " << format_real(v[2])
       << ']';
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

void require(bool ok, std::string_view key, double value) {
    if (!ok) {
        out_of_range(key, message_number(value));
    }
}

void require_choice(std::string_view key, const std::string& value,
                    std::initializer_list<std::string_view> choices) {
    if (std::find(choices.begin(), choices.end(), value) == choices.end()) {
        out_of_range(key, "\"" + value + "\"");
    }
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }
bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0.0; }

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
                std::string message = "unknown key '" + m_where + "." + std::string(name.str()) + "'";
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
    if (const toml::table* t = section(root, "flow")) {
        const TableReader r(*t, "flow", "flow");
        r.real("reynolds", p.flow.reynolds);
        r.string("initial", p.flow.initial);
    }
    if (const toml::table* t = section(root, "domain")) {
        const TableReader r(*t, "domain", "domain");
        r.real3("size", p.domain.size);
        r.int3("cells", p.domain.cells);
    }
    if (const toml::table* t = section(root, "time")) {
        const TableReader r(*t, "time", "time");
        r.real("dt", p.time.dt);
        r.real("strain", p.time.strain);
        if (const toml::node* n = r.find("average_from")) {
            p.time.average_from = as_real("time.average_from", *n);
        }
    }
    if (const toml::table* t = section(root, "coupling")) {
        const TableReader r(*t, "coupling", "coupling");
        std::string scheme = "implicit";
        r.string("scheme", scheme);
        require_choice("coupling.scheme", scheme, {"implicit", "explicit"});
        p.coupling.scheme =
            scheme == "implicit" ? CouplingScheme::implicit : CouplingScheme::explicit_forcing;
    }
    if (const toml::table* t = section(root, "fibers")) {
        const TableReader r(*t, "fibers", "fibers");
        r.real("volume_fraction", p.fibers.volume_fraction);
        r.real("aspect_ratio", p.fibers.aspect_ratio);
        r.integer("points", p.fibers.points);
        r.real("bending_rigidity", p.fibers.bending_rigidity);
        r.real("rotational_coupling", p.fibers.rotational_coupling);
        r.string("placement", p.fibers.placement);
        r.real("orientation_spread", p.fibers.orientation_spread);
        if (const toml::node* n = r.find("seed")) {
            const long long seed = as_integer("fibers.seed", *n);
            if (seed < 0) {
                out_of_range("fibers.seed", std::to_string(seed));
            }
            p.fibers.seed = static_cast<std::uint64_t>(seed);
        }
        if (const toml::node* n = r.find("list")) {
            const auto* arr = n->as_array();
            if (arr == nullptr) {
                wrong_type("fibers.list", "an array of tables ([[fibers.list]])", *n);
            }
            p.fibers.list.clear();
            std::size_t i = 0;
            for (const toml::node& item : *arr) {
                p.fibers.list.push_back(read_fiber_spec(item, i++));
            }
        }
    }
    if (const toml::table* t = section(root, "contact")) {
        const TableReader r(*t, "contact", "contact");
        r.real("shear_rate", p.contact.shear_rate);
        r.real("roughness", p.contact.roughness);
        r.string("friction", p.contact.friction);
        r.real("friction_coefficient", p.contact.friction_coefficient);
        if (const toml::node* n = r.find("stiffness")) {
            if (const auto* s = n->as_string()) {
                if (s->get() != "paper") {
                    out_of_range("contact.stiffness", show(*n));
                }
                p.contact.paper_stiffness = true;
            } else if (n->is_integer() || n->is_floating_point()) {
                p.contact.paper_stiffness = false;
                p.contact.stiffness = as_real("contact.stiffness", *n);
            } else {
                wrong_type("contact.stiffness", "a number or \"paper\"", *n);
            }
        }
        r.real("tangential_stiffness", p.contact.tangential_stiffness);
    }
    if (const toml::table* t = section(root, "lubrication")) {
        const TableReader r(*t, "lubrication", "lubrication");
        r.boolean("enabled", p.lubrication.enabled);
        r.string("prefactors", p.lubrication.prefactors);
    }
    if (const toml::table* t = section(root, "walls")) {
        const TableReader r(*t, "walls", "walls");
        r.real("strength", p.walls.strength);
        r.real("range", p.walls.range);
        r.real("cutoff", p.walls.cutoff);
    }
    if (const toml::table* t = section(root, "output")) {
        const TableReader r(*t, "output", "output");
        r.real("every", p.output.every);
        r.boolean("trajectories", p.output.trajectories);
        r.real("snapshot_every", p.output.snapshot_every);
        r.real("flow_snapshot_every", p.output.flow_snapshot_every);
        r.real("checkpoint_every", p.output.checkpoint_every);
        r.real("checkpoint_wall", p.output.checkpoint_wall);
    }
    if (const toml::table* t = section(root, "limits")) {
        const TableReader r(*t, "limits", "limits");
        r.real("cfl", p.limits.cfl);
        r.real("max_stretch", p.limits.max_stretch);
        r.real("max_overlap", p.limits.max_overlap);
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
            std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
            std::ostringstream os;
            os << source << ":" << line << ":" << column << ": invalid TOML: non-ASCII byte "
               << hex << " outside a comment (a case file is ASCII except in its comments)";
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
            row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                               diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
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

std::string toml_array(const std::array<double, 3>& v) { return show(v); }
std::string toml_array(const std::array<int, 3>& v) { return show(v); }

} // namespace

const std::vector<KeyInfo>& config_keys() {
    static const std::vector<KeyInfo> keys{
        {"flow.reynolds", "-", "> 0", "Reynolds number Re = rho gamma_dot L^2 / eta"},
        {"flow.initial", "-", "\"couette\" or \"rest\"",
         "initial flow: linear Couette profile, or rest with the walls moving from t = 0+"},
        {"domain.size", "L", "3 numbers > 0", "box Lx, Ly, Lz (walls at y = 0 and y = Ly)"},
        {"domain.cells", "-", "3 integers >= 2", "cells nx, ny, nz; Lx/nx = Ly/ny = Lz/nz"},
        {"time.dt", "1/gamma_dot", "> 0 and <= the flow solver's stable limit", "time step"},
        {"time.strain", "-", "> 0", "total strain gamma_dot t of the run"},
        {"time.average_from", "-", "in [0, time.strain)",
         "strain where the averaging window starts (default: time.strain / 2)"},
        {"fibers.volume_fraction", "-", "in [0, 0.6)",
         "phi = n (pi/4) (d/L)^2 / V of randomly placed fibers; 0 = no fibers"},
        {"fibers.aspect_ratio", "-", "> 1", "AR = L/d"},
        {"fibers.points", "-", "an integer in [3, 10000]", "Lagrangian points per fiber N_p"},
        {"fibers.bending_rigidity", "-", "> 0", "B~ = EI / (eta gamma_dot L^4)"},
        {"fibers.rotational_coupling", "-", "in [0, 0.75]",
         "share beta of a segment's rotational slip relative to (1/2) curl u removed per step; "
         "0 = fibers rotate as material lines (docs/fibers.md)"},
        {"fibers.seed", "-", "an integer >= 0", "random placement seed"},
        {"coupling.scheme", "-", "\"implicit\" or \"explicit\"",
         "fiber-fluid coupling: \"implicit\" (converged no-slip coupling of massless fibers, "
         "docs/fibers.md) or \"explicit\" (the seed paper's direct forcing "
         "F = (U - U_ib)/dt, whose loads depend on dt)"},
        {"fibers.placement", "-", "\"lattice\" or \"random\"",
         "random placement: nearly flow-aligned on a jittered lattice, or random sequential "
         "addition within fibers.orientation_spread of x"},
        {"fibers.orientation_spread", "rad", "in (0, pi/2]",
         "half-angle of the cone of directions about x of fibers.placement = \"random\""},
        {"fibers.list", "-", "an array of tables", "explicit fibers, replacing random placement"},
        {"fibers.list.center", "L", "3 numbers, inside the box",
         "centre of mass of an explicit fiber"},
        {"fibers.list.direction", "-", "3 numbers, not all zero",
         "end-to-end direction of an explicit fiber (normalised)"},
        {"fibers.list.shape", "-", "\"straight\" or \"arc\"", "shape of an explicit fiber"},
        {"fibers.list.curvature", "1/L", "in [0, 6.28) (below 2 pi)",
         "curvature of an \"arc\" fiber"},
        {"contact.shear_rate", "-", "> 0", "dimensionless shear rate Gamma = 6 pi eta d^2 gamma_dot / F0"},
        {"contact.roughness", "-", "in (0, 0.25)", "asperity height eps_r = h_r / d"},
        {"contact.friction", "-", "\"load-dependent\", \"constant\" or \"none\"",
         "friction law: Brizmer's load-dependent mu, a constant mu, or frictionless"},
        {"contact.friction_coefficient", "-", ">= 0", "mu when contact.friction = \"constant\""},
        {"contact.stiffness", "-", "a number > 0 or \"paper\"",
         "Hertz scale K: F_n = K 6 pi eta d^2 gamma_dot (|delta|/h_r)^1.5; \"paper\": "
         "F_n = F0 (|delta|/L)^1.5"},
        {"contact.tangential_stiffness", "-", "> 0", "friction spring stiffness ratio k_t / k_n"},
        {"lubrication.enabled", "-", "true or false", "lubrication correction on or off"},
        {"lubrication.prefactors", "-", "\"paper\" or \"theory\"",
         "the seed paper's lubrication prefactors, or the theoretical ones"},
        {"walls.strength", "eta gamma_dot L^3", ">= 0", "Morse wall repulsion strength D_e"},
        {"walls.range", "L", "> 0", "Morse wall repulsion range 1/beta"},
        {"walls.cutoff", "L", "> 0 and < Ly/2", "distance from a wall beyond which it does not push"},
        {"output.every", "strain", "> 0", "interval of timeseries.csv rows"},
        {"output.trajectories", "-", "true or false", "write trajectories.csv"},
        {"output.snapshot_every", "strain", ">= 0", "fiber VTK snapshots interval; 0 = off"},
        {"output.flow_snapshot_every", "strain", ">= 0",
         "flow HDF5/XDMF snapshots interval; 0 = off"},
        {"output.checkpoint_every", "strain", ">= 0", "checkpoint interval; 0 = off"},
        {"output.checkpoint_wall", "minutes", ">= 0", "checkpoint wall-clock interval; 0 = off"},
        {"limits.cfl", "-", "in (0, 1]", "largest advective CFL number before the run stops"},
        {"limits.max_stretch", "-", "> 0", "largest relative fiber segment stretch"},
        {"limits.max_overlap", "d", "> 0", "largest fiber surface overlap"},
    };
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
average_from = 1.5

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
    std::ifstream in(*file, std::ios::binary);
    if (!in) {
        throw InputError("cannot read the case file '" + file->string() + "'");
    }
    std::ostringstream text;
    text << in.rdbuf();
    return parse_config(text.str(), overrides, file->string());
}

double stable_dt_limit(const DomainParams& domain, double cfl_limit) {
    // Advective limit (|u|/dx) dt <= cfl at the wall speed Ly/2. Redirect to
    // NavierStokes::max_stable_dt once the io module may depend on the fluid module.
    const double dx = domain.spacing();
    return cfl_limit * dx / (0.5 * domain.size[1]);
}

void validate(const Parameters& p) {
    require(finite_positive(p.flow.reynolds), "flow.reynolds", p.flow.reynolds);
    require_choice("flow.initial", p.flow.initial, {"couette", "rest"});

    const auto& size = p.domain.size;
    const auto& cells = p.domain.cells;
    if (!std::all_of(size.begin(), size.end(), finite_positive)) {
        out_of_range("domain.size", show(size));
    }
    if (!std::all_of(cells.begin(), cells.end(), [](int n) { return n >= 2; })) {
        out_of_range("domain.cells", show(cells));
    }
    // 1e9 cells is 8 GB per field, beyond any machine this runs on; the bound also keeps every
    // cell index within int.
    if (static_cast<double>(cells[0]) * cells[1] * cells[2] > 1e9) {
        throw InputError("domain.cells = " + show(cells) + ": at most 1e9 cells in all");
    }
    if (!std::isfinite(size[0] * size[1] * size[2])) {
        throw InputError("domain.size = " + show(size) + ": the box volume is not finite");
    }
    const std::array<double, 3> spacing{size[0] / cells[0], size[1] / cells[1],
                                        size[2] / cells[2]};
    for (int d = 1; d < 3; ++d) {
        if (std::abs(spacing[d] - spacing[0]) > 1e-12 * spacing[0]) {
            throw InputError("domain.size = " + show(size) + " and domain.cells = " +
                             show(cells) + ": the grid spacing must be the same in every "
                             "direction to 1e-12 relative (Lx/nx = " + format_real(spacing[0]) +
                             ", Ly/ny = " + format_real(spacing[1]) +
                             ", Lz/nz = " + format_real(spacing[2]) + ")");
        }
    }

    require(finite_positive(p.limits.cfl) && p.limits.cfl <= 1.0, "limits.cfl", p.limits.cfl);
    require(finite_positive(p.limits.max_stretch), "limits.max_stretch", p.limits.max_stretch);
    require(finite_positive(p.limits.max_overlap), "limits.max_overlap", p.limits.max_overlap);

    require(finite_positive(p.time.dt), "time.dt", p.time.dt);
    const double dt_max = stable_dt_limit(p.domain, p.limits.cfl);
    if (p.time.dt > dt_max) {
        throw InputError("time.dt = " + format_real(p.time.dt) + ": must be <= " +
                         format_real(dt_max) +
                         ", the flow solver's stable limit at limits.cfl = " +
                         format_real(p.limits.cfl) + " for this grid");
    }
    require(finite_positive(p.time.strain), "time.strain", p.time.strain);
    if (p.time.average_from) {
        const double a = *p.time.average_from;
        require(std::isfinite(a) && a >= 0.0 && a < p.time.strain, "time.average_from", a);
    }

    const FiberParams& f = p.fibers;
    require(finite_non_negative(f.volume_fraction) && f.volume_fraction < 0.6,
            "fibers.volume_fraction", f.volume_fraction);
    require(std::isfinite(f.aspect_ratio) && f.aspect_ratio > 1.0, "fibers.aspect_ratio",
            f.aspect_ratio);
    if (f.points < 3 || f.points > 10000) {
        out_of_range("fibers.points", std::to_string(f.points));
    }
    require(finite_positive(f.bending_rigidity), "fibers.bending_rigidity", f.bending_rigidity);
    require_choice("fibers.placement", f.placement, {"lattice", "random"});
    require(std::isfinite(f.orientation_spread) && f.orientation_spread > 0.0 &&
                f.orientation_spread <= 0.5 * std::numbers::pi,
            "fibers.orientation_spread", f.orientation_spread);
    require(std::isfinite(f.rotational_coupling) && f.rotational_coupling >= 0.0 &&
                f.rotational_coupling <= 0.75,
            "fibers.rotational_coupling", f.rotational_coupling);
    // n = phi V / ((pi/4) r_p^2), bounded before anything rounds it to an integer.
    const double requested = f.volume_fraction * p.domain.volume() / f.section();
    if (!(requested <= 1e7)) {
        throw InputError("fibers.volume_fraction = " + format_real(f.volume_fraction) +
                         " in a box of " + format_real(p.domain.volume()) + " L^3 asks for " +
                         format_real(requested) + " fibers: at most 1e7");
    }
    if (!f.list.empty() && f.volume_fraction > 0.0) {
        throw InputError("fibers.list (" + std::to_string(f.list.size()) +
                         " fibers) and fibers.volume_fraction = " +
                         format_real(f.volume_fraction) +
                         " > 0 are exclusive: give explicit fibers or a volume fraction");
    }
    for (std::size_t i = 0; i < f.list.size(); ++i) {
        const FiberSpec& s = f.list[i];
        const std::string where = "fibers.list[" + std::to_string(i) + "].";
        const bool inside = std::isfinite(s.center[0]) && std::isfinite(s.center[2]) &&
                            s.center[0] >= 0.0 && s.center[0] < size[0] &&
                            s.center[1] > 0.0 && s.center[1] < size[1] &&
                            s.center[2] >= 0.0 && s.center[2] < size[2];
        if (!inside) {
            throw InputError(where + "center = " + show(s.center) + ": must be " +
                             std::string(key_info("fibers.list.center").range) + " " +
                             show(size));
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
            throw InputError(where + "center = " + show(s.center) + ", direction = " +
                             show(s.direction) + ": the fiber crosses a wall (y ends " +
                             format_real(s.center[1] - half_height) + " and " +
                             format_real(s.center[1] + half_height) + ", walls at 0 and " +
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

    const ContactParams& c = p.contact;
    require(finite_positive(c.shear_rate), "contact.shear_rate", c.shear_rate);
    require(finite_positive(c.roughness) && c.roughness < 0.25, "contact.roughness", c.roughness);
    require_choice("contact.friction", c.friction, {"load-dependent", "constant", "none"});
    require(finite_non_negative(c.friction_coefficient), "contact.friction_coefficient",
            c.friction_coefficient);
    if (!c.paper_stiffness) {
        require(finite_positive(c.stiffness), "contact.stiffness", c.stiffness);
    }
    require(finite_positive(c.tangential_stiffness), "contact.tangential_stiffness",
            c.tangential_stiffness);

    require_choice("lubrication.prefactors", p.lubrication.prefactors, {"paper", "theory"});

    require(finite_non_negative(p.walls.strength), "walls.strength", p.walls.strength);
    require(finite_positive(p.walls.range), "walls.range", p.walls.range);
    if (!(finite_positive(p.walls.cutoff) && p.walls.cutoff < 0.5 * size[1])) {
        throw InputError("walls.cutoff = " + format_real(p.walls.cutoff) + ": must be " +
                         std::string(key_info("walls.cutoff").range) + " = " +
                         format_real(0.5 * size[1]));
    }

    require(finite_positive(p.output.every), "output.every", p.output.every);
    require(finite_non_negative(p.output.snapshot_every), "output.snapshot_every",
            p.output.snapshot_every);
    require(finite_non_negative(p.output.flow_snapshot_every), "output.flow_snapshot_every",
            p.output.flow_snapshot_every);
    require(finite_non_negative(p.output.checkpoint_every), "output.checkpoint_every",
            p.output.checkpoint_every);
    require(finite_non_negative(p.output.checkpoint_wall), "output.checkpoint_wall",
            p.output.checkpoint_wall);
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
    auto line = [&os](std::string_view section_name, std::string_view name,
                      const std::string& value) {
        const KeyInfo& info = key_info(std::string(section_name) + "." + std::string(name));
        os << name << " = " << value << "  # " << info.meaning;
        if (info.unit != "-") {
            os << " [" << info.unit << "]";
        }
        os << "\n";
    };
    auto real = [](double v) { return format_real(v); };
    auto boolean = [](bool v) { return std::string(v ? "true" : "false"); };

    os << "# fibershear resolved configuration: every key, defaults spelled out.\n"
          "# Units: length L (fiber length), time 1/gamma_dot. See docs/input.md.\n";
    os << "\n[flow]\n";
    line("flow", "reynolds", real(p.flow.reynolds));
    line("flow", "initial", escape_string(p.flow.initial));
    os << "\n[domain]\n";
    line("domain", "size", toml_array(p.domain.size));
    line("domain", "cells", toml_array(p.domain.cells));
    os << "\n[time]\n";
    line("time", "dt", real(p.time.dt));
    line("time", "strain", real(p.time.strain));
    line("time", "average_from", real(p.time.averaging_start()));
    os << "\n[fibers]\n";
    line("fibers", "volume_fraction", real(p.fibers.volume_fraction));
    line("fibers", "aspect_ratio", real(p.fibers.aspect_ratio));
    line("fibers", "points", std::to_string(p.fibers.points));
    line("fibers", "bending_rigidity", real(p.fibers.bending_rigidity));
    line("fibers", "rotational_coupling", real(p.fibers.rotational_coupling));
    line("fibers", "placement", escape_string(p.fibers.placement));
    line("fibers", "orientation_spread", real(p.fibers.orientation_spread));
    line("fibers", "seed", std::to_string(p.fibers.seed));
    if (p.fibers.list.empty()) {
        line("fibers", "list", "[]");
    }
    for (const FiberSpec& s : p.fibers.list) {
        os << "\n[[fibers.list]]\n";
        line("fibers.list", "center", toml_array(s.center));
        line("fibers.list", "direction", toml_array(s.direction));
        line("fibers.list", "shape", escape_string(s.shape));
        line("fibers.list", "curvature", real(s.curvature));
    }
    os << "\n[coupling]\n";
    line("coupling", "scheme",
         escape_string(p.coupling.scheme == CouplingScheme::implicit ? "implicit" : "explicit"));
    os << "\n[contact]\n";
    line("contact", "shear_rate", real(p.contact.shear_rate));
    line("contact", "roughness", real(p.contact.roughness));
    line("contact", "friction", escape_string(p.contact.friction));
    line("contact", "friction_coefficient", real(p.contact.friction_coefficient));
    line("contact", "stiffness",
         p.contact.paper_stiffness ? std::string("\"paper\"") : real(p.contact.stiffness));
    line("contact", "tangential_stiffness", real(p.contact.tangential_stiffness));
    os << "\n[lubrication]\n";
    line("lubrication", "enabled", boolean(p.lubrication.enabled));
    line("lubrication", "prefactors", escape_string(p.lubrication.prefactors));
    os << "\n[walls]\n";
    line("walls", "strength", real(p.walls.strength));
    line("walls", "range", real(p.walls.range));
    line("walls", "cutoff", real(p.walls.cutoff));
    os << "\n[output]\n";
    line("output", "every", real(p.output.every));
    line("output", "trajectories", boolean(p.output.trajectories));
    line("output", "snapshot_every", real(p.output.snapshot_every));
    line("output", "flow_snapshot_every", real(p.output.flow_snapshot_every));
    line("output", "checkpoint_every", real(p.output.checkpoint_every));
    line("output", "checkpoint_wall", real(p.output.checkpoint_wall));
    os << "\n[limits]\n";
    line("limits", "cfl", real(p.limits.cfl));
    line("limits", "max_stretch", real(p.limits.max_stretch));
    line("limits", "max_overlap", real(p.limits.max_overlap));
    return os.str();
}

nlohmann::json to_json(const Parameters& p) {
    return node_to_json(toml::parse(to_toml(p)));
}

long requested_fiber_count(const Parameters& p) {
    if (!p.fibers.list.empty()) {
        return static_cast<long>(p.fibers.list.size());
    }
    return std::lround(p.fibers.volume_fraction * p.domain.volume() / p.fibers.section());
}

std::vector<DerivedQuantity> derived_quantities(const Parameters& p) {
    std::vector<DerivedQuantity> out;
    const DomainParams& d = p.domain;
    const long n_fibers = requested_fiber_count(p);
    const double r_p = p.fibers.slenderness();
    const double cells = static_cast<double>(d.cells[0]) * d.cells[1] * d.cells[2];
    const double points = static_cast<double>(n_fibers) * p.fibers.points;

    out.push_back({"fibers", std::to_string(n_fibers),
                   p.fibers.list.empty() ? "random placement at fibers.volume_fraction"
                                         : "explicit fibers.list"});
    out.push_back({"volume fraction",
                   format_real(static_cast<double>(n_fibers) * p.fibers.section() / d.volume()),
                   "n (pi/4) r_p^2 / V of that count"});
    out.push_back({"grid", show(d.cells), std::to_string(static_cast<long>(cells)) + " cells"});
    out.push_back({"box", show(d.size), "L"});
    out.push_back({"dx", format_real(d.spacing()), "L"});
    out.push_back({"ds / dx", format_real(p.fibers.segment_length() / d.spacing()),
                   "fiber point spacing over grid spacing"});
    out.push_back({"steps", std::to_string(std::llround(std::ceil(p.time.strain / p.time.dt - 1e-9))),
                   "time.strain / time.dt"});
    out.push_back({"B", format_real(p.fibers.bending_rigidity / (p.fibers.section() * p.flow.reynolds)),
                   "bending coefficient B~ / ((pi/4) r_p^2 Re), fiber force unit"});
    out.push_back({"F0", format_real(24.0 / (p.contact.shear_rate * p.flow.reynolds)),
                   "friction load scale 24 / (Gamma Re), fiber force unit rho (pi d^2/4) "
                   "gamma_dot^2 L^2"});
    out.push_back({"F0 (viscous units)",
                   format_real(6.0 * std::numbers::pi * r_p * r_p / p.contact.shear_rate),
                   "6 pi r_p^2 / Gamma, eta gamma_dot L^2"});
    if (!p.contact.paper_stiffness) {
        out.push_back({"Hertz scale",
                       format_real(6.0 * std::numbers::pi * r_p * r_p * p.contact.stiffness),
                       "6 pi r_p^2 K, eta gamma_dot L^2"});
    }
    // Fluid: u, v, w, p, body force (3), previous convection (3), right-hand sides and
    // transform work arrays (about 8): some 18 doubles per cell. Fibers: some 40 per point.
    const double bytes = 8.0 * (18.0 * cells + 40.0 * points);
    out.push_back({"memory", format_real(std::round(bytes / 1048576.0 * 10.0) / 10.0),
                   "MiB, estimate"});
    out.push_back({"dt limit (flow)", format_real(stable_dt_limit(d, p.limits.cfl)),
                   "advective CFL limit at limits.cfl and the wall speed Ly/2"});
    if (n_fibers > 0 && !p.contact.paper_stiffness) {
        // DESIGN.md section 4 point 5: spring of stiffness K against a segment's mass.
        const double dt_contact = 1.5e-3 / std::sqrt(p.contact.stiffness) *
                                  std::sqrt(p.contact.roughness / 0.05);
        out.push_back({"dt limit (contact, estimate)", format_real(dt_contact),
                       "1.5e-3 / sqrt(K) sqrt(eps_r / 0.05), a rough estimate"});
    }
    out.push_back({"time.dt", format_real(p.time.dt), "1/gamma_dot"});
    return out;
}

} // namespace fibershear
