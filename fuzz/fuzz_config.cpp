// libFuzzer target of the input path: the bytes are a case file for
// fibershear::parse_config. Lines after a line "#--set" are --set overrides, one per line
// (before it, the text is plain TOML: "#--set" is a TOML comment, so every case file is a valid
// input). The contract under test: parse_config either returns validated Parameters or throws
// InputError with a message; anything else (another exception, a crash, a sanitizer report,
// a hang) is a finding. On success the documented round trip parse_config(to_toml(p)) == p and
// the `fibershear check` outputs (derived_quantities, to_json) must hold too.
//
// Every input goes to parse_config, non-ASCII text included: toml++ 3.3 (Debian 12) reaches
// __builtin_unreachable() on some code points outside comments (marzer/tomlplusplus issues
// #190 and #295), and parse_config's require_ascii refuses every non-ASCII byte outside
// comments before toml++ sees the text. A gap in that guard is a finding here.
#include "core/Error.hpp"
#include "io/Config.hpp"
#include "simulation/DerivedQuantities.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
    std::fprintf(stderr, "fibershear fuzz finding: %s: %s\n", what, detail.c_str());
    std::abort();
}

void check(std::string_view toml_text, const std::vector<std::string>& overrides) {
    fibershear::Parameters p;
    try {
        p = fibershear::parse_config(toml_text, overrides, "fuzz");
    } catch (const fibershear::InputError& e) {
        if (std::string_view(e.what()).empty()) {
            finding("InputError without a message", "");
        }
        return;
    }
    const std::string resolved = fibershear::to_toml(p);
    fibershear::Parameters again;
    try {
        again = fibershear::parse_config(resolved, {}, "resolved");
    } catch (const fibershear::InputError& e) {
        finding("the resolved config of a valid input is refused", e.what() + ("\n" + resolved));
    }
    if (!(again == p)) {
        finding("parse_config(to_toml(p)) != p", resolved);
    }
    (void)fibershear::derived_quantities(p);
    (void)fibershear::to_json(p).dump();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view input(reinterpret_cast<const char*>(data), size);
    constexpr std::string_view marker = "#--set\n";
    std::string_view toml_text = input;
    std::vector<std::string> overrides;
    const std::size_t at = input.find(marker);
    if (at != std::string_view::npos && (at == 0 || input[at - 1] == '\n')) {
        toml_text = input.substr(0, at);
        std::string_view rest = input.substr(at + marker.size());
        while (!rest.empty()) {
            const std::size_t end = std::min(rest.find('\n'), rest.size());
            overrides.emplace_back(rest.substr(0, end));
            rest.remove_prefix(std::min(end + 1, rest.size()));
        }
    }
    try {
        check(toml_text, overrides);
    } catch (const std::exception& e) {
        finding(typeid(e).name(), e.what());
    } catch (...) {
        finding("an exception not derived from std::exception", "");
    }
    return 0;
}
