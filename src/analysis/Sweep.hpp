#pragma once
/// \file Sweep.hpp
/// Parameter sweeps for `fibershear sweep SWEEP.toml [--jobs N]` (docs/design.md section 6):
/// a base case and lists of values for any keys, expanded into points (their full product or
/// zipped), one run directory per point under the sweep's directory, finished points skipped
/// on a rerun (an interrupted sweep resumes), and sweep.csv with one row per point: each swept
/// key under its full name, then NAME and NAME_stderr for every averaged quantity of the
/// points' summary.json files. The run itself is a callback given by the caller.
///
/// The sweep file (docs/rheology.md):
///   base = "case.toml"            # optional, relative to the sweep file
///   [fibers]                      # optional inline sections, merged over the base file
///   volume_fraction = 0.1
///   [sweep]
///   mode = "product"              # or "zip" (all lists the same length); default product
///   [sweep.values]
///   "contact.shear_rate" = [1, 10, 100]
///   "fibers.aspect_ratio" = [10, 16]
///   labels = ["a", "b", ...]      # optional, under [sweep]: one name per point; a point's
///                                 # directory is then point_NNN_NAME and sweep.csv starts
///                                 # with a label column
/// Keys are expanded in the order they appear in the file; in product mode the first key
/// varies slowest.

#include <toml++/toml.h>

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

/// One swept setting of one point: a key "section.key" and its TOML value.
struct SweepOverride {
    std::string key;
    std::shared_ptr<const toml::node> value; ///< a deep copy of the value from the sweep file

    /// The value as TOML text (for `--set key=TEXT`): 100, 0.5, "constant", [32, 48, 32].
    std::string toml_text() const;
    /// The value as a CSV cell: numbers in shortest round-trip form, strings unquoted, arrays
    /// as TOML text.
    std::string csv_text() const;
};

/// One point of a sweep.
struct SweepPoint {
    std::size_t index = 0;                ///< 0-based position in the expansion
    std::vector<SweepOverride> overrides; ///< one per swept key, in key order
    std::string directory;                ///< e.g. point_003_contact.shear_rate=100

    /// `base` with this point's overrides applied (sections created where missing).
    toml::table case_table(const toml::table& base) const;
};

/// A parsed and expanded sweep.
struct SweepSpec {
    std::string source;              ///< the sweep file, for messages
    toml::table base;                ///< the base case (file base, then inline sections)
    std::string mode = "product";    ///< "product" or "zip"
    std::vector<std::string> keys;   ///< swept keys in file order
    std::vector<std::string> labels; ///< sweep.labels: one name per point, or empty
    std::vector<SweepPoint> points;
};

/// Parses sweep TOML text; `base_dir` resolves `base = "file"`. Throws InputError (naming the
/// key) for a missing or empty [sweep.values], a key not of the form section.key or not an
/// input key, a value list that is not a non-empty array, an unknown mode, zip lists of
/// different lengths, or a base file that cannot be read or parsed.
SweepSpec parse_sweep(std::string_view toml_text, const std::filesystem::path& base_dir,
                      const std::string& source = "sweep");

/// parse_sweep on a file (base paths relative to its directory). InputError if unreadable.
SweepSpec load_sweep(const std::filesystem::path& file);

/// Checks every point's case with parse_config before anything runs, so that a bad value in
/// the last point fails at once. Throws InputError naming the point.
void validate_sweep_points(const SweepSpec& spec);

/// True when `point_dir`/summary.json exists, parses, and reports a finished run: "status":
/// "done", which `fibershear run` writes (its other statuses are "instability" and
/// "interrupted").
bool point_finished(const std::filesystem::path& point_dir);
/// The "status" of `point_dir`/summary.json ("done", "instability", "interrupted"); none when
/// the file is missing, does not parse or has no status.
std::optional<std::string> point_status(const std::filesystem::path& point_dir);

/// The files of a finished point that a results store keeps (docs/studies.md, "Results that
/// outlast a session"): what a report needs (log.txt for the part timings and the cost of
/// every attempt), never checkpoints or snapshots. summary.json is
/// last, so that a store entry counts as finished only when the others are in place.
inline constexpr std::array<std::string_view, 5> stored_point_files{
    "case.toml", "config.toml", "log.txt", "timeseries.csv", "summary.json"};

/// Stored with them when the run wrote it: profile.csv, the final mean velocity profile, which
/// shows whether the middle of the gap shears or moves as a plug (a run that stopped on an
/// instability has none).
inline constexpr std::array<std::string_view, 1> optional_point_files{"profile.csv"};

/// Copies a finished point's stored_point_files and optional_point_files from `point_dir` into
/// `store_point_dir` (created), each atomically, summary.json last. IoError when a required
/// file is missing or a file cannot be written.
void store_point(const std::filesystem::path& point_dir,
                 const std::filesystem::path& store_point_dir);

/// Whether two resolved cases (config.toml text) are the same case: the same text, or texts
/// that parse to the same parameters (a case written before a key was added, without it, is
/// the same as one with that key at its default). False when either does not parse.
bool same_case(const std::string& a, const std::string& b);

/// The finished points (a case.toml and a summary.json with "status": "done") anywhere below
/// `root`, in directory order, each with its case text: what `fibershear sweep --reuse ROOT`
/// may take instead of running a point again. Directories that do not parse are skipped.
struct FinishedPoint {
    std::filesystem::path dir;
    std::string case_text;
};
std::vector<FinishedPoint> finished_points_below(const std::filesystem::path& root);

/// The first of `points` whose case is `case_text` (same_case), skipping those in `except`
/// (a point's own directories); nullptr when none is.
const FinishedPoint* find_same_case(const std::vector<FinishedPoint>& points,
                                    const std::string& case_text,
                                    const std::vector<std::filesystem::path>& except);

/// What a results store holds for one point.
enum class StoredPoint {
    absent,    ///< no finished entry
    same,      ///< a finished entry whose case.toml is `case_text`
    different, ///< a finished entry of another case
    unstable   ///< an entry of `case_text` that stopped on an instability (summary.json
               ///< "status": "instability"): rerunning it stops the same way (the runs are
               ///< deterministic), so a sweep skips it unless --force
};

/// Looks up a point's entry in a results store: finished (point_finished) or stopped on an
/// instability, and of which case (same_case). An unstable entry of another case is absent (a
/// sweep reruns and replaces it).
StoredPoint stored_point(const std::filesystem::path& store_point_dir,
                         const std::string& case_text);

/// Whether a point's directory is new or left by an interrupted run.
enum class PointState {
    fresh,   ///< no directory yet
    partial, ///< the directory exists but the point is not finished (resume or overwrite it)
};

/// Runs one point: writes its results (summary.json) into `dir`. Throwing marks the point
/// failed; the sweep goes on with the others.
using RunPointFn = std::function<void(const SweepPoint& point, const toml::table& case_table,
                                      const std::filesystem::path& dir, PointState state)>;

/// What run_sweep did.
struct SweepOutcome {
    std::vector<std::size_t> ran;     ///< indices of points run now and finished
    std::vector<std::size_t> skipped; ///< already finished before this call
    std::vector<std::pair<std::size_t, std::string>> failed; ///< index and error message
    std::vector<std::size_t> not_started; ///< left out because a stop was requested
    std::filesystem::path csv;            ///< sweep.csv
};

/// How run_sweep runs the points.
struct SweepRunOptions {
    int jobs = 1;                     ///< points run at once (each in its own thread)
    bool redo_finished = false;       ///< run finished points again instead of skipping them
    std::ostream* progress = nullptr; ///< one line per point started, skipped, done or failed
    /// Polled before each point is started; true leaves the remaining points unstarted.
    std::function<bool()> stop_requested;
};

/// Runs every unfinished point (up to options.jobs at a time, each in its own thread),
/// rewriting sweep.csv (atomically) after each point and once at the end, so that an
/// interrupted sweep keeps a partial table. Creates `sweep_dir`. IoError when a directory
/// cannot be created. Progress lines name the point as "point I of N (DIR: key=value ...)".
SweepOutcome run_sweep(const SweepSpec& spec, const std::filesystem::path& sweep_dir,
                       const RunPointFn& run, const SweepRunOptions& options);

/// run_sweep with `jobs` at once, finished points skipped, no progress.
SweepOutcome run_sweep(const SweepSpec& spec, const std::filesystem::path& sweep_dir,
                       const RunPointFn& run, int jobs = 1);

/// "key=value key=value" of a point's overrides (values as in sweep.csv), for messages.
std::string describe_point(const SweepPoint& point);

/// Writes `sweep_dir`/sweep.csv from the points' summary.json files, atomically: the swept
/// keys, then NAME, NAME_stderr for every quantity under "averages" (in the order of the
/// first summary that has it). Unfinished points keep their row with empty result cells.
std::filesystem::path write_sweep_csv(const SweepSpec& spec,
                                      const std::filesystem::path& sweep_dir);

} // namespace fibershear
