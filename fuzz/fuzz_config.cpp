// libFuzzer target of the input path (issue 6 item 7): the bytes are a case file for
// fibershear::parse_config. Lines after a line "#--set" are --set overrides, one per line
// (before it, the text is plain TOML: "#--set" is a TOML comment, so every case file is a valid
// input). The contract under test: parse_config either returns validated Parameters or throws
// InputError with a message; anything else (another exception, a crash, a sanitizer report,
// a hang) is a finding. On success the documented round trip parse_config(to_toml(p)) == p and
// the `fibershear check` outputs (derived_quantities, to_json) must hold too.
#include "core/Error.hpp"
#include "io/Config.hpp"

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

/// True if `text` holds, read as UTF-8 (leniently), a code point in U+00A1..U+0499 or
/// U+FB26..U+FEFE. toml++ 3.3 (Debian 12's libtomlplusplus) reaches __builtin_unreachable()
/// in is_non_ascii_horizontal_whitespace() for exactly these when it tests one for whitespace
/// (outside strings and comments, or after a line-ending backslash in a """ string):
/// marzer/tomlplusplus issues #190 and #295, fixed upstream by PR #305. That is undefined
/// behaviour in the Release program too, reported to the lead (issue 6); until Config.cpp
/// refuses such text itself, these inputs are skipped so that the fuzzer can look further.
/// TODO(#6): drop this filter once parse_config rejects non-ASCII text outside strings and
/// comments before calling toml++.
bool has_toml_unreachable_code_point(std::string_view text) {
    for (std::size_t i = 0; i < text.size(); ++i) {
        const auto b0 = static_cast<unsigned char>(text[i]);
        char32_t c = 0;
        if ((b0 & 0xE0U) == 0xC0U && i + 1 < text.size()) {
            c = static_cast<char32_t>(((b0 & 0x1FU) << 6) |
                                    (static_cast<unsigned char>(text[i + 1]) & 0x3FU));
        } else if ((b0 & 0xF0U) == 0xE0U && i + 2 < text.size()) {
            c = static_cast<char32_t>(((b0 & 0x0FU) << 12) |
                                      ((static_cast<unsigned char>(text[i + 1]) & 0x3FU) << 6) |
                                      (static_cast<unsigned char>(text[i + 2]) & 0x3FU));
        }
        if ((c >= 0xA1 && c <= 0x499) || (c >= 0xFB26 && c <= 0xFEFE)) {
            return true;
        }
    }
    return false;
}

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
    if (has_toml_unreachable_code_point(input)) {
        return 0;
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
