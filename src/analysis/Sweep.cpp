#include "analysis/Sweep.hpp"

#include "core/Error.hpp"
#include "io/Config.hpp"
#include "io/CsvTable.hpp"
#include "io/Output.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <fstream>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <thread>

namespace fibershear {

namespace {

namespace fs = std::filesystem;

std::shared_ptr<const toml::node> clone(const toml::node& node) {
    return node.visit([](const auto& v) -> std::shared_ptr<const toml::node> {
        return std::make_shared<std::remove_cvref_t<decltype(v)>>(v);
    });
}

std::string quote_toml_string(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        switch (c) {
        case '"':
            out += "\\\"";
            break;
        case '\\':
            out += "\\\\";
            break;
        case '\n':
            out += "\\n";
            break;
        case '\t':
            out += "\\t";
            break;
        default:
            out += c;
        }
    }
    return out + "\"";
}

/// TOML text of a value; `top_level_raw_string` leaves a top-level string unquoted and a
/// float without the ".0" that keeps it a TOML float (for CSV cells and directory names).
std::string value_text(const toml::node& node, bool top_level_raw_string) {
    if (const auto* i = node.as_integer()) {
        return std::to_string(i->get());
    }
    if (const auto* f = node.as_floating_point()) {
        std::string text = format_number(f->get());
        // Keep it a TOML float so that a round trip preserves the type.
        if (!top_level_raw_string && text.find_first_of(".eEn") == std::string::npos) {
            text += ".0";
        }
        return text;
    }
    if (const auto* b = node.as_boolean()) {
        return b->get() ? "true" : "false";
    }
    if (const auto* s = node.as_string()) {
        return top_level_raw_string ? s->get() : quote_toml_string(s->get());
    }
    if (const auto* a = node.as_array()) {
        std::string out = "[";
        for (std::size_t k = 0; k < a->size(); ++k) {
            out += (k ? ", " : "") + value_text(*a->get(k), false);
        }
        return out + "]";
    }
    std::ostringstream os;
    node.visit([&os](const auto& v) { os << v; });
    return os.str();
}

/// The value in a directory name: numbers, words, arrays joined by 'x'; anything outside
/// [A-Za-z0-9._+-] becomes '-'.
std::string directory_label(const toml::node& node) {
    std::string text;
    if (const auto* a = node.as_array()) {
        for (std::size_t k = 0; k < a->size(); ++k) {
            // Appended piecewise: `"x" + string` trips GCC 12's false -Wrestrict (PR 105329).
            if (k) {
                text += 'x';
            }
            text += directory_label(*a->get(k));
        }
        return text;
    }
    text = value_text(node, true);
    if (node.is_floating_point() && text.size() > 2 && text.ends_with(".0")) {
        text.resize(text.size() - 2);
    }
    for (char& c : text) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                        (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '+' || c == '-';
        if (!ok) {
            c = '-';
        }
    }
    return text;
}

/// Deep merge: tables merge key by key, anything else replaces.
void merge_into(toml::table& target, const toml::table& source) {
    for (const auto& [key, node] : source) {
        if (const auto* sub = node.as_table()) {
            if (auto* existing = target.get_as<toml::table>(key)) {
                merge_into(*existing, *sub);
                continue;
            }
        }
        const toml::key& name = key; // clang 14 cannot capture a structured binding
        node.visit([&](const auto& v) { target.insert_or_assign(name, v); });
    }
}

std::vector<std::string> split_key(const std::string& key) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    while (true) {
        const std::size_t dot = key.find('.', start);
        parts.push_back(key.substr(start, dot - start));
        if (dot == std::string::npos) {
            break;
        }
        start = dot + 1;
    }
    return parts;
}

void set_dotted(toml::table& table, const std::string& key, const toml::node& value) {
    const std::vector<std::string> parts = split_key(key);
    toml::table* current = &table;
    for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
        toml::node* next = current->get(parts[k]);
        if (next == nullptr) {
            current->insert_or_assign(parts[k], toml::table{});
            next = current->get(parts[k]);
        }
        if (!next->is_table()) {
            throw InputError("sweep: " + key + ": '" + parts[k] + "' is not a section");
        }
        current = next->as_table();
    }
    value.visit([&](const auto& v) { current->insert_or_assign(parts.back(), v); });
}

toml::table parse_toml(std::string_view text, const std::string& source) {
    try {
        return toml::parse(text, source);
    } catch (const toml::parse_error& e) {
        std::ostringstream os;
        os << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
           << e.description();
        throw InputError(os.str());
    }
}

std::string read_file(const fs::path& path, const std::string& what) {
    std::optional<std::string> text = read_whole_file(path);
    if (!text) {
        throw InputError("sweep: cannot read " + what + " " + path.string());
    }
    return std::move(*text);
}

std::string padded(std::size_t index, std::size_t width) {
    std::string text = std::to_string(index);
    return std::string(width > text.size() ? width - text.size() : 0, '0') + text;
}

} // namespace

std::string SweepOverride::toml_text() const {
    return value_text(*value, false);
}

std::string SweepOverride::csv_text() const {
    return value_text(*value, true);
}

toml::table SweepPoint::case_table(const toml::table& base) const {
    toml::table out = base;
    for (const auto& o : overrides) {
        set_dotted(out, o.key, *o.value);
    }
    return out;
}

SweepSpec parse_sweep(std::string_view toml_text, const fs::path& base_dir,
                      const std::string& source) {
    const toml::table file = parse_toml(toml_text, source);
    SweepSpec spec;
    spec.source = source;

    // The base case: `base = "file"`, then every inline section of the sweep file over it.
    if (const toml::node* base = file.get("base")) {
        if (const auto* name = base->as_string()) {
            const fs::path path = base_dir / name->get();
            spec.base = parse_toml(read_file(path, "base case"), path.string());
        } else if (const auto* inline_base = base->as_table()) {
            merge_into(spec.base, *inline_base);
        } else {
            throw InputError(source + ": base must be a file name (string) or a table");
        }
    }
    for (const auto& [key, node] : file) {
        if (key == "sweep" || key == "base") {
            continue;
        }
        if (!node.is_table()) {
            throw InputError(source + ": top-level key '" + std::string(key.str()) +
                             "' is not a section; put settings under [section]");
        }
        toml::table section;
        section.insert_or_assign(key.str(), *node.as_table());
        merge_into(spec.base, section);
    }

    const toml::table* sweep = file.get_as<toml::table>("sweep");
    if (sweep == nullptr) {
        throw InputError(source + ": no [sweep] section");
    }
    for (const auto& [key, node] : *sweep) {
        if (key != "mode" && key != "values" && key != "labels") {
            throw InputError(source + ": unknown key sweep." + std::string(key.str()) +
                             " (sweep takes mode, values and labels)");
        }
    }
    if (const toml::node* mode = sweep->get("mode")) {
        if (!mode->is_string() ||
            (mode->as_string()->get() != "product" && mode->as_string()->get() != "zip")) {
            throw InputError(source + ": sweep.mode must be \"product\" or \"zip\"");
        }
        spec.mode = mode->as_string()->get();
    }
    const toml::table* values = sweep->get_as<toml::table>("values");
    if (values == nullptr || values->empty()) {
        throw InputError(source + ": [sweep.values] must list at least one key = [values]");
    }

    // Keys in the order of the file (toml++ tables are sorted by key).
    struct Entry {
        std::string key;
        const toml::array* list;
        toml::source_position at;
    };
    std::vector<Entry> entries;
    for (const auto& [key, node] : *values) {
        const std::string name(key.str());
        if (node.is_table()) {
            throw InputError(std::string(source)
                                 .append(": sweep.values: write the full key in quotes, e.g. \"")
                                 .append(name)
                                 .append(".key\" = [...], not a sub-table"));
        }
        const auto* list = node.as_array();
        if (list == nullptr || list->empty()) {
            throw InputError(std::string(source)
                                 .append(": sweep.values.\"")
                                 .append(name)
                                 .append("\" must be a non-empty array of values"));
        }
        const auto dot = name.find('.');
        if (dot == std::string::npos || dot == 0 || dot + 1 == name.size()) {
            throw InputError(std::string(source)
                                 .append(": sweep key '")
                                 .append(name)
                                 .append("' must be section.key"));
        }
        const auto& known = config_keys();
        const bool is_known = std::any_of(known.begin(), known.end(),
                                          [&](const KeyInfo& info) { return info.name == name; });
        if (!known.empty() && !is_known) {
            const std::string hint = closest_key(name);
            std::string message = std::string(source).append(": sweep key '").append(name);
            message += "' is not an input key";
            if (!hint.empty()) {
                message.append(" (did you mean ").append(hint).append("?)");
            }
            throw InputError(message);
        }
        entries.push_back({name, list, key.source().begin});
    }
    std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
        return a.at.line != b.at.line ? a.at.line < b.at.line : a.at.column < b.at.column;
    });

    std::vector<std::vector<std::shared_ptr<const toml::node>>> lists;
    for (const auto& e : entries) {
        spec.keys.push_back(e.key);
        std::vector<std::shared_ptr<const toml::node>> list;
        for (const auto& v : *e.list) {
            list.push_back(clone(v));
        }
        lists.push_back(std::move(list));
    }

    std::size_t count = 1;
    if (spec.mode == "zip") {
        count = lists.front().size();
        for (std::size_t k = 1; k < lists.size(); ++k) {
            if (lists[k].size() != count) {
                throw InputError(source + ": sweep.mode = \"zip\" needs lists of one length: " +
                                 spec.keys.front() + " has " + std::to_string(count) + ", " +
                                 spec.keys[k] + " has " + std::to_string(lists[k].size()));
            }
        }
    } else {
        for (const auto& list : lists) {
            count *= list.size();
        }
    }
    // Optional names of the points, one each, for their directories and sweep.csv.
    if (const toml::node* labels = sweep->get("labels")) {
        const auto* list = labels->as_array();
        if (list == nullptr || list->size() != count) {
            throw InputError(source + ": sweep.labels must be an array of " +
                             std::to_string(count) + " strings, one per point");
        }
        for (const auto& item : *list) {
            const auto* text = item.as_string();
            const bool plain = text != nullptr && !text->get().empty() &&
                               text->get().size() <= 64 &&
                               std::all_of(text->get().begin(), text->get().end(), [](char c) {
                                   return std::isalnum(static_cast<unsigned char>(c)) || c == '_' ||
                                          c == '-' || c == '.' || c == '=';
                               });
            if (!plain) {
                throw InputError(source + ": sweep.labels: each label must be 1 to 64 of "
                                          "A-Z a-z 0-9 _ - . = (it names a directory)");
            }
            if (std::find(spec.labels.begin(), spec.labels.end(), text->get()) !=
                spec.labels.end()) {
                throw InputError(source + ": sweep.labels: '" + text->get() + "' is given twice");
            }
            spec.labels.push_back(text->get());
        }
    }
    const std::size_t width = std::max<std::size_t>(3, std::to_string(count - 1).size());
    for (std::size_t i = 0; i < count; ++i) {
        SweepPoint point;
        point.index = i;
        std::size_t rest = i;
        std::vector<std::size_t> pick(lists.size());
        if (spec.mode == "zip") {
            std::fill(pick.begin(), pick.end(), i);
        } else {
            // Mixed radix with the last key fastest: the first key varies slowest.
            for (std::size_t k = lists.size(); k-- > 0;) {
                pick[k] = rest % lists[k].size();
                rest /= lists[k].size();
            }
        }
        point.directory = "point_" + padded(i, width);
        if (!spec.labels.empty()) {
            point.directory += "_" + spec.labels[i];
        }
        for (std::size_t k = 0; k < lists.size(); ++k) {
            SweepOverride o{spec.keys[k], lists[k][pick[k]]};
            if (spec.labels.empty()) {
                point.directory += "_" + o.key + "=" + directory_label(*o.value);
            }
            point.overrides.push_back(std::move(o));
        }
        // Keep names within common file-system limits; the index keeps them unique.
        if (point.directory.size() > 200) {
            point.directory.resize(200);
        }
        spec.points.push_back(std::move(point));
    }
    return spec;
}

SweepSpec load_sweep(const fs::path& file) {
    return parse_sweep(read_file(file, "sweep file"), file.parent_path(), file.string());
}

void validate_sweep_points(const SweepSpec& spec) {
    for (const SweepPoint& point : spec.points) {
        std::ostringstream text;
        text << point.case_table(spec.base);
        try {
            parse_config(text.str(), {}, spec.source + " " + point.directory);
        } catch (const InputError& e) {
            throw InputError(spec.source + ": point " + point.directory + ": " + e.what());
        }
    }
}

std::optional<std::string> point_status(const fs::path& point_dir) {
    const fs::path path = point_dir / "summary.json";
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
        return std::nullopt;
    }
    std::ifstream in(path);
    if (!in) {
        return std::nullopt;
    }
    const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
    if (summary.is_discarded() || !summary.is_object()) {
        return std::nullopt; // a summary cut short by the interruption
    }
    const auto it = summary.find("status");
    if (it == summary.end() || !it->is_string()) {
        return std::nullopt;
    }
    return it->get<std::string>();
}

bool point_finished(const fs::path& point_dir) {
    return point_status(point_dir) == "done";
}

void store_point(const fs::path& point_dir, const fs::path& store_point_dir) {
    std::error_code ec;
    fs::create_directories(store_point_dir, ec);
    if (ec) {
        throw IoError("cannot create " + store_point_dir.string() + ": " + ec.message());
    }
    for (const std::string_view name : optional_point_files) {
        if (const std::optional<std::string> text = read_whole_file(point_dir / name)) {
            write_file_atomic(store_point_dir / name, *text);
        }
    }
    for (const std::string_view name : stored_point_files) {
        const std::optional<std::string> text = read_whole_file(point_dir / name);
        if (!text) {
            throw IoError("cannot store " + point_dir.string() + ": " + std::string(name) +
                          " is missing");
        }
        write_file_atomic(store_point_dir / name, *text);
    }
}

bool same_case(const std::string& a, const std::string& b) {
    if (a == b) {
        return true;
    }
    try {
        return parse_config(a) == parse_config(b);
    } catch (const InputError&) {
        return false;
    }
}

std::vector<FinishedPoint> finished_points_below(const fs::path& root) {
    std::vector<FinishedPoint> out;
    std::error_code ec;
    if (!fs::is_directory(root, ec)) {
        return out;
    }
    std::vector<fs::path> dirs;
    for (auto it = fs::recursive_directory_iterator(root, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (it->is_regular_file(ec) && it->path().filename() == "summary.json") {
            dirs.push_back(it->path().parent_path());
        }
    }
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& dir : dirs) {
        const std::optional<std::string> text = read_whole_file(dir / "case.toml");
        if (text && point_status(dir) == "done") {
            out.push_back({dir, *text});
        }
    }
    return out;
}

const FinishedPoint* find_same_case(const std::vector<FinishedPoint>& points,
                                    const std::string& case_text,
                                    const std::vector<fs::path>& except) {
    std::optional<Parameters> wanted;
    try {
        wanted = parse_config(case_text);
    } catch (const InputError&) {
        return nullptr;
    }
    for (const FinishedPoint& point : points) {
        std::error_code ec;
        const bool excepted = std::any_of(except.begin(), except.end(), [&](const fs::path& p) {
            return fs::exists(p, ec) && fs::equivalent(p, point.dir, ec);
        });
        if (excepted) {
            continue;
        }
        if (point.case_text == case_text) {
            return &point;
        }
        try {
            if (parse_config(point.case_text) == *wanted) {
                return &point;
            }
        } catch (const InputError&) {
            // A case of another version that no longer parses is not the same case.
        }
    }
    return nullptr;
}

StoredPoint stored_point(const fs::path& store_point_dir, const std::string& case_text) {
    const std::optional<std::string> status = point_status(store_point_dir);
    if (status != "done" && status != "instability") {
        return StoredPoint::absent;
    }
    const std::optional<std::string> text = read_whole_file(store_point_dir / "case.toml");
    const bool same = text && same_case(*text, case_text);
    if (status == "instability") {
        return same ? StoredPoint::unstable : StoredPoint::absent;
    }
    return same ? StoredPoint::same : StoredPoint::different;
}

std::string describe_point(const SweepPoint& point) {
    std::string text;
    for (std::size_t k = 0; k < point.overrides.size(); ++k) {
        text += (k ? " " : "") + point.overrides[k].key + "=" + point.overrides[k].csv_text();
    }
    return text;
}

SweepOutcome run_sweep(const SweepSpec& spec, const fs::path& sweep_dir, const RunPointFn& run,
                       int jobs) {
    SweepRunOptions options;
    options.jobs = jobs;
    return run_sweep(spec, sweep_dir, run, options);
}

SweepOutcome run_sweep(const SweepSpec& spec, const fs::path& sweep_dir, const RunPointFn& run,
                       const SweepRunOptions& options) {
    std::error_code ec;
    fs::create_directories(sweep_dir, ec);
    if (ec) {
        throw IoError("cannot create " + sweep_dir.string() + ": " + ec.message());
    }
    const std::size_t n = spec.points.size();
    auto name = [&](const SweepPoint& point) {
        return "point " + std::to_string(point.index + 1) + " of " + std::to_string(n) + " (" +
               point.directory + ": " + describe_point(point) + ")";
    };
    std::mutex mutex;
    auto say = [&](const std::string& line) {
        if (options.progress != nullptr) {
            std::lock_guard<std::mutex> lock(mutex);
            *options.progress << "sweep: " << line << std::endl;
        }
    };
    SweepOutcome outcome;
    std::vector<std::size_t> todo;
    for (const SweepPoint& point : spec.points) {
        if (!options.redo_finished && point_finished(sweep_dir / point.directory)) {
            outcome.skipped.push_back(point.index);
            say(name(point) + ": finished before, skipped");
        } else {
            todo.push_back(point.index);
        }
    }
    std::atomic<std::size_t> next{0};
    auto worker = [&]() {
        for (std::size_t k = next++; k < todo.size(); k = next++) {
            const SweepPoint& point = spec.points[todo[k]];
            if (options.stop_requested && options.stop_requested()) {
                std::lock_guard<std::mutex> lock(mutex);
                outcome.not_started.push_back(point.index);
                continue;
            }
            const fs::path dir = sweep_dir / point.directory;
            const PointState state = fs::exists(dir) ? PointState::partial : PointState::fresh;
            say(name(point) + ": running" + (state == PointState::partial ? " (again)" : ""));
            const auto start = std::chrono::steady_clock::now();
            std::string failure;
            try {
                run(point, point.case_table(spec.base), dir, state);
                if (!point_finished(dir)) {
                    failure = "the run left no completed summary.json";
                }
            } catch (const std::exception& e) {
                failure = e.what();
                if (failure.empty()) {
                    failure = "failed";
                }
            }
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            say(name(point) + (failure.empty() ? ": done in " : ": FAILED after ") +
                format_number(std::round(seconds * 10.0) / 10.0) + " s" +
                (failure.empty() ? "" : ": " + failure));
            std::lock_guard<std::mutex> lock(mutex);
            if (failure.empty()) {
                outcome.ran.push_back(point.index);
            } else {
                outcome.failed.emplace_back(point.index, failure);
            }
            // The partial table of an interrupted sweep; a failure to write it here is
            // reported by the final write below.
            try {
                write_sweep_csv(spec, sweep_dir);
            } catch (const IoError&) {
            }
        }
    };
    const std::size_t threads =
        std::min<std::size_t>(static_cast<std::size_t>(std::max(1, options.jobs)), todo.size());
    if (threads <= 1) {
        worker();
    } else {
        std::vector<std::thread> pool;
        for (std::size_t t = 0; t < threads; ++t) {
            pool.emplace_back(worker);
        }
        for (auto& thread : pool) {
            thread.join();
        }
    }
    std::sort(outcome.ran.begin(), outcome.ran.end());
    std::sort(outcome.failed.begin(), outcome.failed.end());
    std::sort(outcome.not_started.begin(), outcome.not_started.end());
    outcome.csv = write_sweep_csv(spec, sweep_dir);
    return outcome;
}

fs::path write_sweep_csv(const SweepSpec& spec, const fs::path& sweep_dir) {
    // Summaries of finished points, with "averages" in file order (ordered_json).
    std::vector<nlohmann::ordered_json> summaries(spec.points.size());
    std::vector<std::string> names;
    for (const SweepPoint& point : spec.points) {
        const fs::path dir = sweep_dir / point.directory;
        if (!point_finished(dir)) {
            continue;
        }
        std::ifstream in(dir / "summary.json");
        nlohmann::ordered_json summary = nlohmann::ordered_json::parse(in, nullptr, false);
        if (summary.is_discarded() || !summary.contains("averages") ||
            !summary["averages"].is_object()) {
            continue;
        }
        for (const auto& [name, value] : summary["averages"].items()) {
            if (std::find(names.begin(), names.end(), name) == names.end()) {
                names.push_back(name);
            }
        }
        summaries[point.index] = std::move(summary);
    }
    auto cell = [](const nlohmann::ordered_json& entry, const char* field) -> std::string {
        if (!entry.is_object() || !entry.contains(field) || !entry[field].is_number()) {
            return ""; // missing, or null for a value that could not be computed
        }
        return format_number(entry[field].get<double>());
    };
    std::string text = spec.labels.empty() ? "" : "label,";
    for (std::size_t k = 0; k < spec.keys.size(); ++k) {
        text += (k ? "," : "") + csv_escape(spec.keys[k]);
    }
    for (const auto& name : names) {
        text += ',';
        text += csv_escape(name);
        text += ',';
        text += csv_escape(name + "_stderr");
    }
    text += "\n";
    for (const SweepPoint& point : spec.points) {
        if (!spec.labels.empty()) {
            text += csv_escape(spec.labels[point.index]) + ",";
        }
        for (std::size_t k = 0; k < point.overrides.size(); ++k) {
            if (k) {
                text += ',';
            }
            text += csv_escape(point.overrides[k].csv_text());
        }
        const auto& summary = summaries[point.index];
        for (const auto& name : names) {
            const bool has = summary.is_object() && summary["averages"].contains(name);
            const nlohmann::ordered_json entry =
                has ? summary["averages"][name] : nlohmann::ordered_json();
            text += ',';
            text += cell(entry, "mean");
            text += ',';
            text += cell(entry, "stderr");
        }
        text += "\n";
    }
    fs::path path = sweep_dir / "sweep.csv";
    write_file_atomic(path, text);
    return path;
}

} // namespace fibershear
