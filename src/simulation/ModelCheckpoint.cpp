#include "simulation/ModelCheckpoint.hpp"

#include "core/Error.hpp"
#include "io/Config.hpp"

#include <array>
#include <cstddef>
#include <span>
#include <sstream>
#include <utility>
#include <vector>

namespace fibershear {

namespace {

/// The FiberSet arrays the next step reads, with their dataset names.
std::vector<std::pair<const char*, PointArrays FiberSet::*>> fiber_arrays() {
    return {{"position", &FiberSet::position},
            {"previous_position", &FiberSet::previous_position},
            {"velocity", &FiberSet::velocity},
            {"fluid_velocity", &FiberSet::fluid_velocity},
            {"previous_fluid_velocity", &FiberSet::previous_fluid_velocity},
            {"coupling_force", &FiberSet::coupling_force},
            {"coupling_torque", &FiberSet::coupling_torque},
            {"interaction_force", &FiberSet::interaction_force}};
}

template <Location Loc> std::span<const double> storage(const Field<Loc>& f) {
    return {f.data(), f.size()};
}

template <Location Loc> std::span<double> storage(Field<Loc>& f) {
    return {f.data(), f.size()};
}

/// The first line that differs between two texts, as "line N of ... is 'a' here and 'b' in
/// the checkpoint".
std::string first_difference(const std::string& here, const std::string& stored) {
    std::istringstream a(here);
    std::istringstream b(stored);
    std::string la;
    std::string lb;
    for (int line = 1;; ++line) {
        const bool more_a = static_cast<bool>(std::getline(a, la));
        const bool more_b = static_cast<bool>(std::getline(b, lb));
        if (!more_a && !more_b) {
            return "the same text with another hash (damaged)";
        }
        if (!more_a) {
            la = "(end)";
        }
        if (!more_b) {
            lb = "(end)";
        }
        if (la != lb) {
            std::ostringstream os;
            os << "line " << line << " of the case's resolved config is '" << la << "' here and '"
               << lb << "' in the checkpoint";
            return os.str();
        }
    }
}

void expect_equal(std::int64_t here, std::int64_t stored, const std::string& what,
                  const CheckpointReader& in) {
    if (here != stored) {
        std::ostringstream os;
        os << "checkpoint " << in.path().string() << " does not belong to this case: " << what
           << " is " << here << " here and " << stored << " in the checkpoint";
        throw InputError(os.str());
    }
}

/// params with what a resume may change ([output], [limits], time.strain and
/// time.average_from) at its defaults.
Parameters case_defining(const Parameters& params) {
    Parameters p = params;
    p.output = OutputParams{};
    p.limits = LimitParams{};
    p.time.strain = TimeParams{}.strain;
    p.time.average_from.reset();
    return p;
}

/// "[a, b, c]".
template <typename T> std::string triple(const std::array<T, 3>& v) {
    std::ostringstream os;
    os << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
    return os.str();
}

/// The fluid (velocity, pressure, convection history), the fibers and the friction springs
/// of `in`, into `model` (whose sizes the arrays must have): the fluid into the whole-grid
/// target of its partition (the flow itself on one rank; FlowPartition::scatter hands it out
/// on several). On rank 0 only; the clocks are left to the caller.
void read_state(Model& model, const CheckpointReader& in) {
    const WholeFlowTarget flow = model.partition().load_target();
    in.read("fluid/u", storage(flow.velocity->x));
    in.read("fluid/v", storage(flow.velocity->y));
    in.read("fluid/w", storage(flow.velocity->z));
    in.read("fluid/p", storage(*flow.pressure));
    const char* history[3] = {"fluid/convection_u", "fluid/convection_v", "fluid/convection_w"};
    for (std::size_t c = 0; c < 3; ++c) {
        in.read(history[c], std::span<double>(*flow.convection[c]));
    }
    if (Suspension* s = model.suspension()) {
        FiberSet& fibers = s->fibers();
        for (const auto& [name, member] : fiber_arrays()) {
            PointArrays& a = fibers.*member;
            const std::string base = std::string("fibers/") + name;
            in.read(base + "/x", std::span<double>(a.x));
            in.read(base + "/y", std::span<double>(a.y));
            in.read(base + "/z", std::span<double>(a.z));
        }
        in.read("fibers/tension", std::span<double>(fibers.tension));

        const std::vector<std::int64_t> pair_ids = in.get_int64s("contacts/fibers");
        const std::vector<double> values = in.get_doubles("contacts/values");
        const std::size_t n = pair_ids.size() / 2;
        if (pair_ids.size() != 2 * n || values.size() != 5 * n) {
            throw InputError("checkpoint " + in.path().string() +
                             ": contacts/fibers and contacts/values do not match in size");
        }
        std::vector<ContactRecord> springs(n);
        for (std::size_t k = 0; k < n; ++k) {
            const std::int64_t a = pair_ids[2 * k];
            const std::int64_t b = pair_ids[2 * k + 1];
            if (a < 0 || b < a || b >= s->count()) {
                throw InputError("checkpoint " + in.path().string() +
                                 ": a friction spring names a fiber that does not exist");
            }
            ContactRecord& r = springs[k];
            r.fiber_a = static_cast<int>(a);
            r.fiber_b = static_cast<int>(b);
            r.location_a = values[5 * k];
            r.location_b = values[5 * k + 1];
            r.spring = Vec3{values[5 * k + 2], values[5 * k + 3], values[5 * k + 4]};
        }
        s->interactions().set_contact_history(std::move(springs));
    }
}

} // namespace

std::string case_config_text(const Parameters& params) {
    const Parameters p = case_defining(params);
    // Without to_toml's comments and blank lines: a reworded comment must not make the
    // checkpoints of earlier builds look like another case.
    std::istringstream lines(to_toml(p));
    std::string text;
    std::string line;
    while (std::getline(lines, line)) {
        bool quoted = false;
        std::size_t end = line.size();
        for (std::size_t i = 0; i < line.size(); ++i) {
            if (line[i] == '"' && (i == 0 || line[i - 1] != '\\')) {
                quoted = !quoted;
            } else if (line[i] == '#' && !quoted) {
                end = i;
                break;
            }
        }
        while (end > 0 && (line[end - 1] == ' ' || line[end - 1] == '\t')) {
            --end;
        }
        if (end > 0) {
            text.append(line, 0, end).push_back('\n');
        }
    }
    return text;
}

bool same_case_config(const std::string& stored_config, const Parameters& params) {
    if (stored_config == case_config_text(params)) {
        return true;
    }
    try {
        return case_defining(parse_config(stored_config)) == case_defining(params);
    } catch (const InputError&) {
        return false;
    }
}

std::uint64_t case_config_hash(const Parameters& params) {
    const std::string text = case_config_text(params);
    return fnv1a64(std::as_bytes(std::span<const char>(text.data(), text.size())));
}

namespace {

/// On several ranks, rank 0's fibers and friction springs (read from a checkpoint there) on
/// every rank, which keeps every fiber (docs/scaling.md, "Fibers across ranks"). Collective;
/// nothing to do on one rank.
void share_fibers(Model& model) {
    const RunRanks& ranks = model.ranks();
    Suspension* suspension = model.suspension();
    if (ranks.size() == 1 || suspension == nullptr) {
        return;
    }
    FiberSet& fibers = suspension->fibers();
    for (const auto& [name, member] : fiber_arrays()) {
        PointArrays& a = fibers.*member;
        ranks.broadcast(a.x);
        ranks.broadcast(a.y);
        ranks.broadcast(a.z);
    }
    ranks.broadcast(fibers.tension);
    constexpr std::size_t per = 7; // fiber_a, fiber_b, location_a, location_b, spring
    std::vector<ContactRecord> springs = suspension->interactions().contact_history();
    double count = static_cast<double>(springs.size());
    ranks.broadcast(std::span<double>(&count, 1));
    std::vector<double> values(per * static_cast<std::size_t>(count));
    if (ranks.rank() == 0) {
        for (std::size_t r = 0; r < springs.size(); ++r) {
            const ContactRecord& c = springs[r];
            const double record[per] = {static_cast<double>(c.fiber_a),
                                        static_cast<double>(c.fiber_b),
                                        c.location_a,
                                        c.location_b,
                                        c.spring.x,
                                        c.spring.y,
                                        c.spring.z};
            std::copy(record, record + per, values.begin() + static_cast<std::ptrdiff_t>(per * r));
        }
    }
    ranks.broadcast(values);
    if (ranks.rank() != 0) {
        springs.assign(static_cast<std::size_t>(count), ContactRecord{});
        for (std::size_t r = 0; r < springs.size(); ++r) {
            const double* v = values.data() + per * r;
            springs[r] = {static_cast<int>(v[0]), static_cast<int>(v[1]), v[2], v[3],
                          Vec3{v[4], v[5], v[6]}};
        }
        suspension->interactions().set_contact_history(std::move(springs));
    }
}

} // namespace

void save_model(const Model& model, const Clock& clock, CheckpointWriter& out) {
    save_model(model, model.partition().gather(true), clock, out);
}

void save_model(const Model& model, const WholeFlowView& whole, const Clock& clock,
                CheckpointWriter& out) {
    const std::string config = case_config_text(model.parameters());
    out.put("case/config", std::string_view(config));
    out.put("case/hash", case_config_hash(model.parameters()));
    out.put("clock/step", static_cast<std::int64_t>(clock.step));
    out.put("clock/dt", clock.dt);

    const FractionalStep& flow = model.partition().flow();
    out.put("fluid/u", storage(whole.velocity->x));
    out.put("fluid/v", storage(whole.velocity->y));
    out.put("fluid/w", storage(whole.velocity->z));
    out.put("fluid/p", storage(*whole.pressure));
    out.put("fluid/time", flow.time());
    out.put("fluid/steps", static_cast<std::int64_t>(flow.step_count()));
    out.put("fluid/has_history", static_cast<std::int64_t>(flow.has_history() ? 1 : 0));
    const char* history[3] = {"fluid/convection_u", "fluid/convection_v", "fluid/convection_w"};
    for (std::size_t c = 0; c < 3; ++c) {
        out.put(history[c], std::span<const double>(*whole.convection[c]));
    }

    const Suspension* suspension = model.suspension();
    out.put("fibers/count", static_cast<std::int64_t>(suspension ? suspension->count() : 0));
    out.put("fibers/points", static_cast<std::int64_t>(model.parameters().fibers.points));
    if (!suspension) {
        return;
    }
    const FiberSet& fibers = suspension->fibers();
    for (const auto& [name, member] : fiber_arrays()) {
        const PointArrays& a = fibers.*member;
        const std::string base = std::string("fibers/") + name;
        out.put(base + "/x", std::span<const double>(a.x));
        out.put(base + "/y", std::span<const double>(a.y));
        out.put(base + "/z", std::span<const double>(a.z));
    }
    out.put("fibers/tension", std::span<const double>(fibers.tension));

    const std::vector<ContactRecord>& springs = suspension->interactions().contact_history();
    std::vector<std::int64_t> pair_ids;
    std::vector<double> values;
    pair_ids.reserve(2 * springs.size());
    values.reserve(5 * springs.size());
    for (const ContactRecord& r : springs) {
        pair_ids.push_back(r.fiber_a);
        pair_ids.push_back(r.fiber_b);
        values.insert(values.end(),
                      {r.location_a, r.location_b, r.spring.x, r.spring.y, r.spring.z});
    }
    out.put("contacts/fibers", std::span<const std::int64_t>(pair_ids));
    out.put("contacts/values", std::span<const double>(values));
}

void load_model(Model& model, Clock& clock, const CheckpointReader& in) {
    load_model(model, clock, &in);
}

void load_model(Model& model, Clock& clock, const CheckpointReader* reader) {
    const Parameters& params = model.parameters();
    // Rank 0 checks and reads; the others learn its outcome (the same InputError on every
    // rank) and then the clock.
    double stored_clock[4] = {0.0, 0.0, 0.0, 0.0}; // clock/step, fluid/time, steps, history
    run_on_root(model.ranks(), [&] {
        const CheckpointReader& in = *reader;
        const std::string config = case_config_text(params);
        if (in.get_uint64("case/hash") != case_config_hash(params) &&
            !same_case_config(in.get_string("case/config"), params)) {
            throw InputError("checkpoint " + in.path().string() + " is of another case: " +
                             first_difference(config, in.get_string("case/config")));
        }
        const Suspension* suspension = model.suspension();
        expect_equal(suspension ? suspension->count() : 0, in.get_int64("fibers/count"),
                     "the fiber count", in);
        expect_equal(params.fibers.points, in.get_int64("fibers/points"), "fibers.points", in);
        const double dt = in.get_double("clock/dt");
        if (dt != params.time.dt) {
            std::ostringstream os;
            os << "checkpoint " << in.path().string() << " has dt = " << dt << ", the case "
               << params.time.dt;
            throw InputError(os.str());
        }
        read_state(model, in);
        stored_clock[0] = static_cast<double>(in.get_int64("clock/step"));
        stored_clock[1] = in.get_double("fluid/time");
        stored_clock[2] = static_cast<double>(in.get_int64("fluid/steps"));
        stored_clock[3] = in.get_int64("fluid/has_history") != 0 ? 1.0 : 0.0;
    });
    model.partition().scatter();
    share_fibers(model);
    model.ranks().broadcast(stored_clock);
    model.partition().flow().restore_clock(stored_clock[1], static_cast<long>(stored_clock[2]),
                                           stored_clock[3] != 0.0);
    clock.step = static_cast<long>(stored_clock[0]);
    clock.dt = params.time.dt; // the checkpoint's, checked equal
}

void load_initial_state(Model& model, const CheckpointReader& in) {
    load_initial_state(model, &in);
}

void load_initial_state(Model& model, const CheckpointReader* reader) {
    run_on_root(model.ranks(), [&] {
        const CheckpointReader& in = *reader;
        const Parameters& params = model.parameters();
        Parameters stored;
        try {
            stored = parse_config(in.get_string("case/config"));
        } catch (const InputError& e) {
            throw InputError("start.from: the case of " + in.path().string() +
                             " does not read with this build: " + e.what());
        }
        const auto refuse = [&](const std::string& key, const std::string& here,
                                const std::string& there) {
            throw InputError("start.from: " + in.path().string() + " cannot start this case: " +
                             key + " is " + here + " here and " + there +
                             " in the checkpoint (a warm start "
                             "needs the same box, grid, fiber count and points per fiber)");
        };
        if (stored.domain.size != params.domain.size) {
            refuse("domain.size", triple(params.domain.size), triple(stored.domain.size));
        }
        if (stored.domain.cells != params.domain.cells) {
            refuse("domain.cells", triple(params.domain.cells), triple(stored.domain.cells));
        }
        const Suspension* suspension = model.suspension();
        const std::int64_t count = suspension ? suspension->count() : 0;
        if (in.get_int64("fibers/count") != count) {
            refuse("the fiber count", std::to_string(count),
                   std::to_string(in.get_int64("fibers/count")));
        }
        if (count > 0 && in.get_int64("fibers/points") != params.fibers.points) {
            refuse("fibers.points", std::to_string(params.fibers.points),
                   std::to_string(in.get_int64("fibers/points")));
        }
        read_state(model, in);
    });
    model.partition().scatter();
    share_fibers(model);
    // A new clock, and no convection history: the first step is a cold start's, so that a
    // change of dt does not extrapolate the history of another step.
    model.partition().flow().restore_clock(0.0, 0, false);
}

} // namespace fibershear
