// The input file (docs/design.md sections 2 and 6): defaults, every class of input
// error naming its key and range, --set parsing, and the resolved config round-trip.
#include "core/Error.hpp"
#include "io/Config.hpp"

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <string>
#include <vector>

namespace fibershear {
namespace {

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
    try {
        parse_config(text, sets);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(Config, EmptyInputIsTheDefaultCase) {
    const Parameters p = parse_config("");
    Parameters expected;
    expected.time.average_from = 0.5 * expected.time.strain; // resolved default
    EXPECT_EQ(p, expected);
    // The defaults of docs/design.md section 2.
    EXPECT_EQ(p.flow.reynolds, 0.1);
    EXPECT_EQ(p.flow.initial_flow, InitialFlow::couette);
    EXPECT_EQ(p.fibers.placement, FiberPlacement::lattice);
    EXPECT_EQ(p.coupling.scheme, CouplingScheme::implicit);
    EXPECT_EQ(p.fibers.aspect_ratio, 16.0);
    EXPECT_EQ(p.fibers.points, 17);
    EXPECT_EQ(p.fibers.bending_rigidity, 0.07);
    EXPECT_EQ(p.contact.shear_rate, 10.0);
    EXPECT_EQ(p.contact.roughness, 0.05);
    EXPECT_EQ(p.contact.friction_law, FrictionModel::load_dependent);
    EXPECT_EQ(p.contact.stiffness_law, ContactStiffness::rate_independent);
    EXPECT_EQ(p.lubrication.prefactor_set, LubricationPrefactors::paper);
    EXPECT_EQ(p.time.dt, 1e-4);
    EXPECT_TRUE(p.lubrication.enabled);
}

TEST(Config, DefaultCaseAveragesFromHalfItsStrainUnlessSet) {
    const Parameters p = parse_config(default_case_toml(), {}, "default");
    EXPECT_EQ(p.time.averaging_start(), 0.5 * p.time.strain);
    // A shorter run keeps a valid window: it follows the strain.
    const Parameters shorter = parse_config(default_case_toml(), {"time.strain=1"}, "default");
    EXPECT_EQ(shorter.time.averaging_start(), 0.5);
    const Parameters set =
        parse_config(default_case_toml(), {"time.strain=1", "time.average_from=0.25"}, "default");
    EXPECT_EQ(set.time.averaging_start(), 0.25);
}

TEST(Config, IntegerWhereARealIsExpectedIsFine) {
    const Parameters p = parse_config("[contact]\nshear_rate = 10\n[domain]\nsize = [2, 2, 2]\n");
    EXPECT_EQ(p.contact.shear_rate, 10.0);
    EXPECT_EQ(p.domain.size[1], 2.0);
}

struct ErrorCase {
    const char* what;
    std::string toml;
    std::vector<std::string> sets;
    std::vector<std::string> expected; ///< substrings of the message
};

TEST(Config, EveryErrorClassNamesTheKeyAndTheRange) {
    const std::vector<ErrorCase> cases{
        {"negative Reynolds number",
         "[flow]\nreynolds = -1\n",
         {},
         {"flow.reynolds = -1: must be > 0"}},
        {"nan", "[flow]\nreynolds = nan\n", {}, {"flow.reynolds", "must be > 0"}},
        {"unknown key with a hint",
         "[flow]\nreynold = 1\n",
         {},
         {"unknown key 'flow.reynold'", "did you mean 'flow.reynolds'"}},
        {"unknown section", "[flw]\nreynolds = 1\n", {}, {"unknown section 'flw'", "'flow'"}},
        {"unknown key in a fiber entry",
         "[[fibers.list]]\ncentre = [1, 1, 1]\ndirection = [1, 0, 0]\n",
         {},
         {"unknown key 'fibers.list[0].centre'", "fibers.list.center"}},
        {"wrong type: integer",
         "[fibers]\npoints = 17.5\n",
         {},
         {"fibers.points must be an integer"}},
        {"wrong type: number",
         "[flow]\nreynolds = \"big\"\n",
         {},
         {"flow.reynolds must be a number", "string"}},
        {"wrong type: boolean",
         "[lubrication]\nenabled = 1\n",
         {},
         {"lubrication.enabled must be a boolean"}},
        {"wrong type: array",
         "[domain]\ncells = [8, 8]\n",
         {},
         {"domain.cells must be an array of 3 integers"}},
        {"zero cells",
         "[domain]\ncells = [0, 8, 8]\nsize = [1, 1, 1]\n",
         {},
         {"domain.cells = [0, 8, 8]", ">= 2"}},
        {"uneven box",
         "[domain]\nsize = [2, 2, 2.1]\ncells = [32, 32, 32]\n",
         {},
         {"domain.size", "domain.cells", "same in every direction", "1e-12"}},
        {"dt above the stable limit",
         "[time]\ndt = 0.1\n",
         {},
         {"time.dt = 0.1", "must be <= 0.03125", "stable limit"}},
        {"zero strain", "[time]\nstrain = 0\n", {}, {"time.strain = 0: must be > 0"}},
        {"averaging past the end",
         "[time]\nstrain = 1\naverage_from = 1\n",
         {},
         {"time.average_from = 1: must be in [0, time.strain)"}},
        {"volume fraction",
         "[fibers]\nvolume_fraction = 0.7\n",
         {},
         {"fibers.volume_fraction = 0.7: must be in [0, 0.6)"}},
        {"points", "[fibers]\npoints = 2\n", {}, {"fibers.points = 2", "[3, 10000]"}},
        {"points overflow", "[fibers]\npoints = 99999999999\n", {}, {"fibers.points"}},
        {"negative seed", "[fibers]\nseed = -3\n", {}, {"fibers.seed = -3", ">= 0"}},
        {"list and volume fraction",
         "[fibers]\nvolume_fraction = 0.1\n[[fibers.list]]\ncenter = [1, 1, 1]\n"
         "direction = [1, 0, 0]\n",
         {},
         {"fibers.list", "fibers.volume_fraction", "exclusive"}},
        {"zero direction",
         "[[fibers.list]]\ncenter = [1, 1, 1]\ndirection = [0, 0, 0]\n",
         {},
         {"fibers.list[0].direction", "not all zero"}},
        {"centre outside",
         "[[fibers.list]]\ncenter = [1, 3, 1]\ndirection = [1, 0, 0]\n",
         {},
         {"fibers.list[0].center", "inside the box"}},
        {"fiber through a wall",
         "[[fibers.list]]\ncenter = [1, 0.3, 1]\ndirection = [0, 1, 0]\n",
         {},
         {"fibers.list[0]", "crosses a wall"}},
        {"missing direction",
         "[[fibers.list]]\ncenter = [1, 1, 1]\n",
         {},
         {"fibers.list[0]", "direction"}},
        {"bad shape",
         "[[fibers.list]]\ncenter = [1, 1, 1]\ndirection = [1, 0, 0]\nshape = \"helix\"\n",
         {},
         {"fibers.list[0].shape", "\"straight\" or \"arc\""}},
        {"stiffness word",
         "[contact]\nstiffness = \"soft\"\n",
         {},
         {"contact.stiffness", "a number > 0 or \"paper\""}},
        {"stiffness negative",
         "[contact]\nstiffness = -5\n",
         {},
         {"contact.stiffness = -5", "a number > 0 or \"paper\""}},
        {"stiffness type",
         "[contact]\nstiffness = true\n",
         {},
         {"contact.stiffness must be a number or \"paper\""}},
        {"friction law",
         "[contact]\nfriction = \"sticky\"\n",
         {},
         {"contact.friction = \"sticky\"", "\"load-dependent\", \"constant\" or \"none\""}},
        {"roughness",
         "[contact]\nroughness = 0.3\n",
         {},
         {"contact.roughness = 0.3: must be in (0, 0.25)"}},
        {"initial flow",
         "[flow]\ninitial = \"turbulent\"\n",
         {},
         {"flow.initial", "\"couette\" or \"rest\""}},
        {"coupling scheme",
         "[coupling]\nscheme = \"semi\"\n",
         {},
         {"coupling.scheme = \"semi\": must be \"implicit\" or \"explicit\""}},
        {"fiber sub-steps", "[coupling]\nsubsteps = 0\n", {}, {"coupling.substeps = 0", "[1, 16]"}},
        {"fiber sub-steps with the explicit scheme",
         "[coupling]\nscheme = \"explicit\"\nsubsteps = 2\n",
         {},
         {"coupling.substeps = 2", "only with coupling.scheme = \"implicit\""}},
        {"wall cutoff", "[walls]\ncutoff = 5\n", {}, {"walls.cutoff = 5.0", "< Ly/2"}},
        {"output interval", "[output]\nevery = 0\n", {}, {"output.every = 0: must be > 0"}},
        {"cfl limit", "[limits]\ncfl = 2\n", {}, {"limits.cfl = 2: must be in (0, 1]"}},
        {"section that is not a table", "flow = 3\n", {}, {"'flow' must be a table"}},
        {"invalid TOML", "[flow\nreynolds = 1\n", {}, {"invalid TOML", "input:1"}},
        {"override of an unknown key",
         "",
         {"flow.reynold=1"},
         {"unknown key 'flow.reynold'", "flow.reynolds"}},
        {"override out of range", "", {"flow.reynolds=-2"}, {"flow.reynolds = -2", "> 0"}},
        {"override without =", "", {"flow.reynolds"}, {"--set flow.reynolds", "section.key=value"}},
        {"override key form", "", {"reynolds=1"}, {"--set reynolds=1", "section.key"}},
        {"override that is a bare word",
         "",
         {"flow.reynolds=fast"},
         {"flow.reynolds must be a number", "string"}},
    };
    for (const ErrorCase& c : cases) {
        const std::string message = error_of(c.toml, c.sets);
        for (const std::string& part : c.expected) {
            EXPECT_NE(message.find(part), std::string::npos)
                << c.what << ": message \"" << message << "\" lacks \"" << part << "\"";
        }
    }
}

TEST(Config, MalformedValuesGiveInputErrorsNotCrashes) {
    // Each must throw InputError (not another exception) with the expected part.
    const std::vector<std::pair<std::string, std::string>> cases{
        {"time.dt=2026-01-01", "time.dt must be a number (got date"},
        {"fibers.list=[1,2]", "fibers.list[0] must be a table"},
        {"fibers.list={a=1}", "fibers.list must be an array of tables"},
        {"flow.reynolds=", "flow.reynolds must be a number (got string"},
        {"flow.reynolds=1e400", "flow.reynolds must be a number"},
        {"domain.cells=[8,8,8.0]", "domain.cells must be an array of 3 integers"},
        {"domain.cells=[8,8,99999999999]", "domain.cells"},
        {"domain.cells=[2000,2000,2000]", "at most 1e9 cells"},
        {"domain.size=[1,1,\"a\"]", "domain.size must be an array of 3 numbers"},
        {"flow.initial=[1]", "flow.initial must be a string"},
        {"fibers.seed=1.5", "fibers.seed must be an integer"},
        {"output.every=inf", "output.every = inf: must be > 0"},
        {"flow.reynolds.x=1", "the key must be section.key"},
        {".x=1", "the key must be section.key"},
    };
    for (const auto& [set, expected] : cases) {
        try {
            parse_config("", {set});
            ADD_FAILURE() << set << ": accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
                << set << ": " << e.what();
        }
    }
}

TEST(Config, SetParsesTomlValuesAndBareWords) {
    const Parameters p = parse_config(
        "[flow]\nreynolds = 1\n",
        {"domain.cells=[16, 16, 16]", "domain.size=[1,1,1]", "contact.friction=constant",
         "contact.stiffness=paper", "lubrication.enabled=false", "flow.reynolds=0.5",
         "flow.initial=\"rest\"", "fibers.seed=7", "output.every = 0.25",
         "fibers.list=[{center=[0.5,0.5,0.5], direction=[1,0,0]}]"});
    EXPECT_EQ(p.domain.cells, (std::array<int, 3>{16, 16, 16}));
    EXPECT_EQ(p.contact.friction_law, FrictionModel::constant);
    EXPECT_EQ(p.contact.stiffness_law, ContactStiffness::paper);
    EXPECT_FALSE(p.lubrication.enabled);
    EXPECT_EQ(p.flow.reynolds, 0.5); // the override wins over the file
    EXPECT_EQ(p.flow.initial_flow, InitialFlow::rest);
    EXPECT_EQ(p.fibers.seed, 7U);
    EXPECT_EQ(p.output.every, 0.25);
    ASSERT_EQ(p.fibers.list.size(), 1U);
    EXPECT_EQ(p.fibers.list[0].center[0], 0.5);
    // A bare word with a dash is a string too.
    EXPECT_EQ(parse_config("", {"contact.friction=load-dependent"}).contact.friction_law,
              FrictionModel::load_dependent);
    EXPECT_EQ(parse_config("", {"coupling.scheme=explicit"}).coupling.scheme,
              CouplingScheme::explicit_);
    // The later of two overrides of one key wins.
    EXPECT_EQ(parse_config("", {"flow.reynolds=2", "flow.reynolds=3"}).flow.reynolds, 3.0);
}

TEST(Config, ParseOverrideSplitsAtTheFirstEquals) {
    const Override o = parse_override(" flow.initial = a=b ");
    EXPECT_EQ(o.key, "flow.initial");
    EXPECT_EQ(o.value, "a=b");
}

TEST(Config, ResolvedConfigRoundTrips) {
    Parameters p;
    p.flow = {0.37, InitialFlow::rest};
    p.domain.size = {1.5, 3.0, 0.75};
    p.domain.cells = {20, 40, 10};
    p.time.dt = 3.0e-4;
    p.time.strain = 7.5;
    p.time.average_from = 2.0 / 3.0;
    p.fibers.aspect_ratio = 12.5;
    p.fibers.points = 21;
    p.fibers.bending_rigidity = 0.2;
    p.fibers.seed = 123456789012345ULL;
    p.fibers.list = {FiberSpec{{0.1, 1.5, 0.2}, {1.0, 0.1, 0.0}, "straight", 0.0},
                     FiberSpec{{1.0, 1.0, 0.5}, {0.0, 0.0, 1.0}, "arc", 1.0 / 3.0}};
    p.fibers.placement = FiberPlacement::random;
    p.contact = {
        100.0, 2.5, 0.005, FrictionModel::constant, 0.3, ContactStiffness::rate_independent,
        42.5,  0.3};
    p.lubrication = {false, LubricationPrefactors::theory};
    p.coupling.scheme = CouplingScheme::explicit_;
    p.walls = {2.0, 0.01, 0.1};
    p.output = {0.05, true, 1.0, 2.0, 3.0, 15.0};
    p.limits = {0.3, 0.02, 0.25};
    validate(p);
    const std::string text = to_toml(p);
    EXPECT_EQ(parse_config(text), p) << text;

    Parameters paper = parse_config("[contact]\nstiffness = \"paper\"\n");
    EXPECT_EQ(parse_config(to_toml(paper)), paper);

    // Every documented key is spelled out in the resolved config of the default case
    // (fibers.list entries appear only when there are fibers).
    const Parameters defaults = parse_config("");
    const toml::table written = toml::parse(to_toml(defaults));
    for (const KeyInfo& key : config_keys()) {
        const std::string name(key.name);
        if (name.rfind("fibers.list.", 0) == 0) {
            continue;
        }
        EXPECT_TRUE(written.at_path(name)) << name << " missing from the resolved config";
    }
}

TEST(Config, ClosestKeySuggestsTyposOnly) {
    EXPECT_EQ(closest_key("contact.frictin"), "contact.friction");
    EXPECT_EQ(closest_key("fibres.points"), "fibers.points");
    EXPECT_EQ(closest_key("completely.unrelated.thing"), "");
}

} // namespace
} // namespace fibershear
