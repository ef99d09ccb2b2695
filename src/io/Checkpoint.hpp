#pragma once
/// \file Checkpoint.hpp
/// Checkpoint files of a run, one HDF5 file per checkpoint in a
/// directory (the run's `checkpoint/`), named `checkpoint_<step>.h5`.
///
/// Writing (the model calls `put` once per piece of state, then `commit`):
///
///     CheckpointWriter writer(run_dir / "checkpoint", step);
///     writer.put("fluid/u", u_values);                 // std::span<const double>
///     writer.put("contacts/keys", keys);               // std::span<const std::uint64_t>
///     writer.put("rng/state", rng_state_text);         // std::string_view
///     writer.put("clock/step", std::int64_t{step});    // scalars: give the exact type
///     writer.commit();                                 // atomic; rotates the directory
///
/// Every `put` goes straight to `checkpoint_<step>.h5.tmp`, with a checksum (FNV-1a 64 of the
/// value bytes, attribute `fnv1a64`) per dataset. `commit` adds the index of the datasets and
/// the format version, syncs the file to disk, renames it to `checkpoint_<step>.h5` and syncs
/// the directory; only then are older checkpoints deleted, keeping the newest two (the new one
/// and the newest older one). Checkpoints of a later step than the new one are deleted too:
/// they belong to a trajectory the run has gone back from (a resume that fell back past a
/// damaged checkpoint). A writer destroyed without commit leaves the directory as it was.
///
/// Reading (resume):
///
///     CheckpointReader reader(run_dir / "checkpoint");  // newest valid checkpoint
///     for (const std::string& w : reader.warnings()) log(w);
///     std::vector<double> u = reader.get_doubles("fluid/u");
///     reader.read("fluid/u", u_field_storage);         // into a buffer of the right size
///     std::int64_t step = reader.get_int64("clock/step");
///
/// The reader verifies, at construction, the format version, every dataset's readability and
/// checksum. A damaged newest checkpoint is skipped with a warning (returned, for the caller to
/// log) in favour of the previous one; a checkpoint of another format version, or no valid
/// checkpoint at all, is an InputError (exit status 2). Temporary files of an interrupted write
/// (`*.h5.tmp`) are never read. A missing dataset or a size mismatch in `read` is an
/// InputError too: the checkpoint does not belong to this case.
///
/// Names are HDF5 paths without a leading '/' ("fluid/u"); names under "_checkpoint/" are
/// reserved. A name cannot be both a dataset and a group ("fluid" and "fluid/u").

#include "io/Hdf5File.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fibershear {

/// The checkpoint layout this build writes and reads. Bump it whenever the set, the meaning or
/// the shape of the datasets that Model/Simulation store changes.
inline constexpr std::int64_t k_checkpoint_format_version = 2;

/// FNV-1a 64-bit hash of `bytes` (the checksum stored per dataset).
std::uint64_t fnv1a64(std::span<const std::byte> bytes);

/// `directory / "checkpoint_<step>.h5"`.
std::filesystem::path checkpoint_path(const std::filesystem::path& directory, std::int64_t step);

/// The checkpoint files in `directory` (names `checkpoint_<digits>.h5` only, so temporaries
/// are left out), newest (largest step) first, with their steps. Empty if the directory is
/// missing.
struct CheckpointEntry {
    std::int64_t step;
    std::filesystem::path path;
};
std::vector<CheckpointEntry> list_checkpoints(const std::filesystem::path& directory);

class CheckpointWriter {
  public:
    /// Starts checkpoint `step` (>= 0) in `directory` (created if missing). IoError if the
    /// temporary file cannot be created.
    CheckpointWriter(std::filesystem::path directory, std::int64_t step);

    /// Stores a 1-D array, or a scalar (read back by the scalar getters), or a string.
    /// IoError on a repeated or invalid name (empty, leading '/', "//", a newline, reserved
    /// "_checkpoint/"), on a write failure, or after commit.
    void put(const std::string& name, std::span<const double> values);
    void put(const std::string& name, std::span<const std::int64_t> values);
    void put(const std::string& name, std::span<const std::uint64_t> values);
    void put(const std::string& name, double value);
    void put(const std::string& name, std::int64_t value);
    void put(const std::string& name, std::uint64_t value);
    void put(const std::string& name, std::string_view text);

    /// Completes the checkpoint atomically (see the file comment) and rotates the directory.
    /// Returns the final path. IoError on failure (full disk): the directory then still holds
    /// the previous checkpoints unchanged.
    std::filesystem::path commit();

    std::int64_t step() const { return m_step; }

  private:
    void check_name(const std::string& name) const;
    void finish_dataset(const std::string& name, const char* kind, std::uint64_t checksum);
    void rotate() const;

    std::filesystem::path m_directory;
    std::int64_t m_step;
    std::optional<Hdf5File> m_file; ///< empty after commit
    std::vector<std::string> m_names;
};

class CheckpointReader {
  public:
    /// Opens and verifies the newest valid checkpoint in `directory` (see the file comment).
    explicit CheckpointReader(const std::filesystem::path& directory);

    /// Opens and verifies one given checkpoint file; InputError if it is damaged or of another
    /// format version.
    static CheckpointReader open_file(const std::filesystem::path& file);

    const std::filesystem::path& path() const { return m_file.path(); }
    std::int64_t step() const { return m_step; }
    std::int64_t format_version() const { return m_version; }
    /// One message per damaged newer checkpoint that was skipped, newest first.
    const std::vector<std::string>& warnings() const { return m_warnings; }
    /// The dataset names, in the order they were put.
    const std::vector<std::string>& names() const { return m_names; }
    bool contains(const std::string& name) const;

    /// Whole arrays. InputError if `name` is missing or of another type.
    std::vector<double> get_doubles(const std::string& name) const;
    std::vector<std::int64_t> get_int64s(const std::string& name) const;
    std::vector<std::uint64_t> get_uint64s(const std::string& name) const;
    /// Scalars: InputError unless the dataset holds exactly one value of this type.
    double get_double(const std::string& name) const;
    std::int64_t get_int64(const std::string& name) const;
    std::uint64_t get_uint64(const std::string& name) const;
    std::string get_string(const std::string& name) const;
    /// Reads an array into `out`, which must have exactly its size (InputError otherwise,
    /// naming both sizes): restores state into preallocated storage.
    void read(const std::string& name, std::span<double> out) const;
    void read(const std::string& name, std::span<std::int64_t> out) const;
    void read(const std::string& name, std::span<std::uint64_t> out) const;

  private:
    CheckpointReader(Hdf5File file, std::int64_t step, std::int64_t version,
                     std::vector<std::string> names);
    static CheckpointReader verified(const std::filesystem::path& file);
    std::string kind_of(const std::string& name) const;

    Hdf5File m_file;
    std::int64_t m_step = 0;
    std::int64_t m_version = 0;
    std::vector<std::string> m_names;
    std::vector<std::string> m_warnings;
};

} // namespace fibershear
