// Whether a checkpoint belongs to a case (simulation/ModelCheckpoint.hpp, same_case_config):
// the checkpoints of an older build, whose resolved config lacks a key added since, resume
// when the new key's default is the physics they ran, and are refused otherwise.
#include "io/Config.hpp"
#include "simulation/ModelCheckpoint.hpp"

#include <gtest/gtest.h>

#include <string>

namespace fibershear {
namespace {

/// `text` without the line that starts with `key` (as an older build wrote it).
std::string without_line(std::string text, const std::string& key) {
    const std::size_t at = text.find("\n" + key);
    EXPECT_NE(at, std::string::npos) << key;
    if (at != std::string::npos) {
        text.erase(at + 1, text.find('\n', at + 1) - at);
    }
    return text;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) {
        text.replace(at, from.size(), to);
    }
    return text;
}

TEST(CheckpointCase, OlderConfigWithoutANewKeyAtItsDefaultIsTheSameCase) {
    const Parameters params = parse_config("[fibers]\nvolume_fraction = 0.05\n");
    const std::string text = case_config_text(params);
    EXPECT_TRUE(same_case_config(text, params));
    const std::string older = without_line(text, "load_scale = ");
    ASSERT_NE(older, text);
    EXPECT_TRUE(same_case_config(older, params));
    // A resume may change the outputs, the limits and the strain, never the physics.
    Parameters extended = params;
    extended.time.strain = 7.0;
    extended.output.every = 0.5;
    EXPECT_TRUE(same_case_config(older, extended));
}

TEST(CheckpointCase, OtherPhysicsOrAnUnreadableTextIsAnotherCase) {
    const Parameters params = parse_config("[fibers]\nvolume_fraction = 0.05\n");
    const std::string text = case_config_text(params);
    EXPECT_FALSE(same_case_config(replaced(text, "load_scale = 1.0", "load_scale = 2.0"), params));
    // The older build's checkpoint of a case run at another load scale than the default.
    Parameters scaled = params;
    scaled.contact.load_scale = 2.0;
    EXPECT_FALSE(same_case_config(without_line(text, "load_scale = "), scaled));
    EXPECT_FALSE(same_case_config(replaced(text, "reynolds = 0.1", "reynolds = 0.5"), params));
    EXPECT_FALSE(same_case_config("[contact]\nload_scal = 1.0\n", params));
    EXPECT_FALSE(same_case_config("not toml = = =", params));
}

} // namespace
} // namespace fibershear
