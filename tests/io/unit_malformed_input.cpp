// Malformed case files: every one is refused with an InputError (exit status
// 2) whose message names the problem: the key, the allowed range, or the line and column of a
// TOML syntax error. The expected texts follow the messages Config.cpp is written to give
// (key = value: must be <documented range>; "unknown key ... (did you mean ...)"; "... must be
// <type> (got <type> <value>)"; "<source>:<line>:<column>: invalid TOML: ...").
#include "core/Error.hpp"
#include "io/Config.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace fibershear;

namespace {

struct Case {
    const char* name;
    std::string toml;
    std::vector<std::string> expected; ///< substrings of the message, all required
    std::vector<std::string> overrides = {};
};

std::string message_of(const Case& c) {
    try {
        (void)parse_config(c.toml, c.overrides, "case.toml");
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        return std::string("NOT AN InputError: ") + e.what();
    }
    return "ACCEPTED";
}

const std::string k_small_box = "[domain]\nsize = [2.0, 2.0, 2.0]\ncells = [16, 16, 16]\n";

std::vector<Case> malformed_cases() {
    return {
        // TOML syntax: the line and column of the error.
        {"missing value", "[flow]\nreynolds = \n", {"case.toml:2:", "invalid TOML"}},
        {"unterminated string", "[flow]\ninitial = \"couette\n", {"case.toml:2:", "invalid TOML"}},
        {"unterminated table header", "[flow\nreynolds = 0.1\n", {"case.toml:1:", "invalid TOML"}},
        {"triple bracket header", "[[[flow]]]\n", {"case.toml:1:", "invalid TOML"}},
        {"bare words", "this is not toml\n", {"case.toml:1:", "invalid TOML"}},
        {"control character in a string",
         "[flow]\ninitial = \"a\x01z\"\n",
         {"case.toml:2:", "invalid TOML"}},
        // Duplicates are TOML errors.
        {"duplicate key",
         "[flow]\nreynolds = 0.1\nreynolds = 0.2\n",
         {"case.toml:3:", "invalid TOML"}},
        {"duplicate table",
         "[flow]\nreynolds = 0.1\n[flow]\ninitial = \"rest\"\n",
         {"case.toml:3:", "invalid TOML"}},
        // Unicode garbage: invalid UTF-8 anywhere, and valid but wrong text in a string.
        {"invalid utf-8", "[flow]\ninitial = \"\xc3\x28\"\n", {"case.toml:2:", "invalid TOML"}},
        {"stray bytes", "\xff\xfe[flow]\n", {"case.toml:1:", "invalid TOML"}},
        // Outside comments only ASCII reaches toml++ (3.3.0 has UB on some code points).
        {"non-ascii choice",
         "[flow]\ninitial = \"couett\xc3\xa9\"\n",
         {"case.toml:2:18: invalid TOML: non-ASCII byte 0xc3 outside a comment"}},
        {"non-ascii key",
         "[flow]\nr\xc3\xa9ynolds = 0.1\n",
         {"case.toml:2:2: invalid TOML: non-ASCII byte 0xc3"}},
        {"non-ascii after a hash in a string",
         "[flow]\ninitial = \"#\xc3\xa9\"\n",
         {"case.toml:2:13: invalid TOML: non-ASCII byte 0xc3"}},
        {"non-ascii in --set",
         "",
         {"--set:1:2: invalid TOML: non-ASCII byte 0xc3"},
         {"flow.initial=\"\xc3\xa9\""}},
        // Unknown names, with a hint for a near miss.
        {"misspelt key",
         "[flow]\nreynold = 0.1\n",
         {"unknown key 'flow.reynold'", "did you mean 'flow.reynolds'?"}},
        {"misspelt section",
         "[fiber]\npoints = 17\n",
         {"unknown section 'fiber'", "did you mean 'fibers'?"}},
        {"transposed section", "[flwo]\nreynolds = 0.1\n", {"unknown section 'flwo'"}},
        {"key outside a section",
         "reynolds = 0.1\n",
         {"key 'reynolds' outside any section", "did you mean 'flow.reynolds'", "under [flow]"}},
        {"misspelt list key",
         k_small_box + "[[fibers.list]]\ncentre = [1.0, 1.0, 1.0]\ndirection = [1.0, 0.0, 0.0]\n",
         {"unknown key 'fibers.list[0].centre'", "did you mean 'fibers.list.center'?"}},
        // Wrong types: the key, the expected type and what was given.
        {"string for a number",
         "[time]\ndt = \"fast\"\n",
         {"time.dt must be a number", "got string", "fast"}},
        {"real for an integer",
         "[fibers]\npoints = 17.5\n",
         {"fibers.points must be an integer", "17.5"}},
        {"integer for a boolean",
         "[lubrication]\nenabled = 1\n",
         {"lubrication.enabled must be a boolean (true or false)"}},
        {"number for a string", "[flow]\ninitial = 0\n", {"flow.initial must be a string"}},
        {"array for a number", "[flow]\nreynolds = [0.1]\n", {"flow.reynolds must be a number"}},
        {"table for a number",
         "[flow]\nreynolds = { value = 0.1 }\n",
         {"flow.reynolds must be a number"}},
        {"date for a number",
         "[flow]\nreynolds = 1979-05-27\n",
         {"flow.reynolds must be a number", "1979-05-27"}},
        {"section is a value", "flow = 3\n", {"'flow' must be a table ([flow])"}},
        {"stiffness word",
         "[contact]\nstiffness = \"hard\"\n",
         {"contact.stiffness = ", "hard", ": must be a number > 0 or \"paper\""}},
        {"stiffness boolean",
         "[contact]\nstiffness = true\n",
         {"contact.stiffness must be a number or \"paper\""}},
        // Bad arrays.
        {"two cells",
         "[domain]\ncells = [16, 16]\n",
         {"domain.cells must be an array of 3 integers"}},
        {"real cell count",
         "[domain]\ncells = [16, 16.5, 16]\n",
         {"domain.cells must be an array of 3 integers"}},
        {"string in size",
         "[domain]\nsize = [2.0, \"2\", 2.0]\n",
         {"domain.size must be an array of 3 numbers"}},
        {"nested array",
         "[domain]\nsize = [[2.0], 2.0, 2.0]\n",
         {"domain.size must be an array of 3 numbers"}},
        // The placement and rotational-coupling keys.
        {"unknown placement",
         "[fibers]\nplacement = \"grid\"\n",
         {"fibers.placement", "\"lattice\"", "\"random\""}},
        {"placement not a string", "[fibers]\nplacement = 1\n", {"fibers.placement"}},
        {"zero orientation spread",
         "[fibers]\norientation_spread = 0.0\n",
         {"fibers.orientation_spread = 0", "(0, pi/2]"}},
        {"rotational coupling above its range",
         "[fibers]\nrotational_coupling = 0.9\n",
         {"fibers.rotational_coupling = 0.9", "[0, 0.75]"}},
        {"negative rotational coupling",
         "[fibers]\nrotational_coupling = -0.1\n",
         {"fibers.rotational_coupling = -0.1", "[0, 0.75]"}},
        {"list not of tables",
         "[fibers]\nlist = 3\n",
         {"fibers.list must be an array of tables ([[fibers.list]])"}},
        {"list of numbers",
         "[fibers]\nlist = [1, 2]\n",
         {"fibers.list[0] must be a table with center and direction"}},
        {"fiber without direction",
         k_small_box + "[[fibers.list]]\ncenter = [1.0, 1.0, 1.0]\n",
         {"fibers.list[0] needs both center and direction"}},
        // Out of range, with the documented range.
        {"negative reynolds", "[flow]\nreynolds = -1\n", {"flow.reynolds = -1: must be > 0"}},
        {"unknown initial flow",
         "[flow]\ninitial = \"poiseuille\"\n",
         {"flow.initial = \"poiseuille\": must be \"couette\" or \"rest\""}},
        {"one cell",
         "[domain]\ncells = [1, 16, 16]\n",
         {"domain.cells = [1, 16, 16]: must be 3 integers >= 2"}},
        {"unequal spacing",
         "[domain]\nsize = [2.0, 2.0, 2.0]\ncells = [16, 32, 16]\n",
         {"the grid spacing must be the same in every direction"}},
        {"negative seed", "[fibers]\nseed = -1\n", {"fibers.seed = -1: must be an integer >= 0"}},
        {"two points",
         "[fibers]\npoints = 2\n",
         {"fibers.points = 2: must be an integer in [3, 10000]"}},
        {"volume fraction too high",
         "[fibers]\nvolume_fraction = 0.7\n",
         {"fibers.volume_fraction = 0.7: must be in [0, 0.6)"}},
        {"friction law",
         "[contact]\nfriction = \"coulomb\"\n",
         {"contact.friction = \"coulomb\": must be \"load-dependent\", \"constant\" or \"none\""}},
        {"roughness too high",
         "[contact]\nroughness = 0.3\n",
         {"contact.roughness = 0.3: must be in (0, 0.25)"}},
        {"time step above the flow limit",
         k_small_box + "[time]\ndt = 1.0\n",
         {"time.dt = 1.0: must be <= ", "stable limit"}},
        {"averaging after the end",
         "[time]\nstrain = 2.0\naverage_from = 2.0\n",
         {"time.average_from = 2: must be in [0, time.strain)"}},
        {"wall cutoff beyond the middle",
         k_small_box + "[walls]\ncutoff = 1.5\n",
         {"walls.cutoff = 1.5: must be > 0 and < Ly/2 = 1.0"}},
        {"cfl above one", "[limits]\ncfl = 2\n", {"limits.cfl = 2: must be in (0, 1]"}},
        {"fiber outside the box",
         k_small_box + "[[fibers.list]]\ncenter = [1.0, 3.0, 1.0]\ndirection = [1.0, 0.0, 0.0]\n",
         {"fibers.list[0].center = [1.0, 3.0, 1.0]: must be 3 numbers, inside the box"}},
        {"zero direction",
         k_small_box + "[[fibers.list]]\ncenter = [1.0, 1.0, 1.0]\ndirection = [0, 0, 0]\n",
         {"fibers.list[0].direction = [0.0, 0.0, 0.0]: must be 3 numbers, not all zero"}},
        {"fiber through a wall",
         k_small_box + "[[fibers.list]]\ncenter = [1.0, 0.2, 1.0]\ndirection = [0, 1, 0]\n",
         {"fibers.list[0].", "the fiber crosses a wall"}},
        {"list and volume fraction",
         k_small_box + "[fibers]\nvolume_fraction = 0.1\n[[fibers.list]]\n"
                       "center = [1.0, 1.0, 1.0]\ndirection = [1.0, 0.0, 0.0]\n",
         {"are exclusive"}},
        // Huge numbers.
        {"integer overflow",
         "[fibers]\nseed = 99999999999999999999\n",
         {"case.toml:2:", "invalid TOML"}},
        {"points beyond int",
         "[fibers]\npoints = 9223372036854775807\n",
         {"fibers.points = 9223372036854775807: must be an integer in [3, 10000]"}},
        {"too many cells",
         "[domain]\nsize = [2.0, 2.0, 2.0]\ncells = [100000, 100000, 100000]\n",
         {"domain.cells = [100000, 100000, 100000]: at most 1e9 cells in all"}},
        {"infinite box volume",
         "[domain]\nsize = [1e200, 1e200, 1e200]\ncells = [2, 2, 2]\n",
         {"the box volume is not finite"}},
        // phi 0.5 in a 1e6^3 box with 2 cells: 1.6e20 fibers requested.
        {"absurd fiber count",
         "[domain]\nsize = [1e6, 1e6, 1e6]\ncells = [2, 2, 2]\n[fibers]\nvolume_fraction = 0.5\n",
         {"fibers: at most 1e7"}},
        {"real overflow", "[flow]\nreynolds = 1e400\n", {"case.toml:2:", "invalid TOML", "1e400"}},
        // nan and inf.
        {"nan", "[flow]\nreynolds = nan\n", {"flow.reynolds = nan: must be > 0"}},
        {"inf", "[flow]\nreynolds = inf\n", {"flow.reynolds = inf: must be > 0"}},
        {"minus inf step", "[time]\ndt = -inf\n", {"time.dt = -inf: must be > 0"}},
        {"nan in size",
         "[domain]\nsize = [nan, 2.0, 2.0]\n",
         {"domain.size = [nan, 2.0, 2.0]: must be 3 numbers > 0"}},
        {"inf strain", "[time]\nstrain = +inf\n", {"time.strain = inf: must be > 0"}},
        {"nan curvature",
         k_small_box + "[[fibers.list]]\ncenter = [1.0, 1.0, 1.0]\ndirection = [1.0, 0.0, 0.0]\n"
                       "shape = \"arc\"\ncurvature = nan\n",
         {"fibers.list[0].curvature = nan: must be in [0, 6.28) (below 2 pi)"}},
        // --set overrides.
        {"override without value",
         "",
         {"--set flow.reynolds: expected section.key=value"},
         {"flow.reynolds"}},
        {"override with a deep key",
         "",
         {"--set flow.reynolds.x=1: the key must be section.key"},
         {"flow.reynolds.x=1"}},
        {"override of an unknown key", "", {"unknown key 'flow.reynold'"}, {"flow.reynold=1"}},
        {"override into a value", "flow = 3\n", {"'flow' is not a table"}, {"flow.reynolds=1"}},
        {"override out of range", "", {"flow.reynolds = -1: must be > 0"}, {"flow.reynolds=-1"}},
        {"override of the wrong type", "", {"time.dt must be a number"}, {"time.dt=fast"}},
    };
}

} // namespace

TEST(MalformedInput, EachCaseIsAnInputErrorWithItsMessage) {
    for (const Case& c : malformed_cases()) {
        const std::string message = message_of(c);
        for (const std::string& expected : c.expected) {
            EXPECT_NE(message.find(expected), std::string::npos)
                << "case '" << c.name << "': expected \"" << expected << "\" in \"" << message
                << "\"";
        }
        EXPECT_EQ(message.find('\n'), std::string::npos)
            << "case '" << c.name << "': a one-line message, got \"" << message << "\"";
    }
}

// The examples and the built-in default case are accepted: the table above is not refusing
// everything.
TEST(MalformedInput, ValidCasesAreAccepted) {
    EXPECT_NO_THROW((void)parse_config(""));
    EXPECT_NO_THROW((void)parse_config(k_small_box + "[time]\ndt = 1e-3\n"));
    EXPECT_NO_THROW((void)parse_config("", {"flow.reynolds=0.2", "contact.friction=none"}));
    EXPECT_NO_THROW((void)parse_config(
        k_small_box + "[[fibers.list]]\ncenter = [1.0, 1.0, 1.0]\ndirection = [1.0, 0.0, 0.0]\n"));
    // Non-ASCII in comments is fine, also after a '#' that a string did not hide.
    EXPECT_NO_THROW((void)parse_config("# r\xc3\xa9sum\xc3\xa9\n[flow]\nreynolds = 0.1 # \xce\xb7\n"
                                       "initial = \"rest\" # '\xc3\xa9'\n"));
}
