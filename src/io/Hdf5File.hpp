#pragma once
/// \file Hdf5File.hpp
/// A small RAII wrapper of the HDF5 C API for checkpoints and flow snapshots:
/// groups, named N-D datasets of double, int64 and uint64, string, integer and double
/// attributes,
/// and atomic creation (the file is written as `NAME.tmp` and renamed to NAME by commit(),
/// so that a reader never sees a half-written file and an older file of the same name
/// survives until the new one is complete). Every failure throws fibershear::IoError naming
/// the file (and the dataset or attribute). HDF5's own error printing is switched off: the
/// IoError message is the report.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace fibershear {

class Hdf5File {
  public:
    /// Opens an existing file for reading. IoError if it is missing or not a valid HDF5 file.
    static Hdf5File open_read(const std::filesystem::path& path);
    /// Creates `path` atomically: the data go to `path` + ".tmp" (truncated if present) and
    /// appear under `path` only on commit(). IoError if the temporary file cannot be created.
    static Hdf5File create(const std::filesystem::path& path);

    Hdf5File(Hdf5File&& other) noexcept;
    Hdf5File& operator=(Hdf5File&& other) noexcept;
    Hdf5File(const Hdf5File&) = delete;
    Hdf5File& operator=(const Hdf5File&) = delete;
    /// Closes the file. A created file that was never committed is abandoned: its temporary
    /// file is removed and `path` is left as it was.
    ~Hdf5File();

    /// The final path of the file.
    const std::filesystem::path& path() const { return m_path; }
    bool writable() const { return m_writable; }

    /// Flushes and closes a created file, syncs it to disk and renames it to path(); after
    /// this the object is closed. IoError on any failure (full disk, permission), with the
    /// temporary file removed and path() untouched.
    void commit();

    /// Creates group `name` ("a/b": intermediate groups too). IoError if it exists.
    void create_group(const std::string& name);
    /// True if a link `name` ("a/b/c") exists (a group or a dataset).
    bool exists(const std::string& name) const;

    /// Writes a 1-D dataset `name` (intermediate groups are created).
    void write(const std::string& name, std::span<const double> values);
    void write(const std::string& name, std::span<const std::int64_t> values);
    void write(const std::string& name, std::span<const std::uint64_t> values);
    /// Writes an N-D dataset of doubles with dimensions `dims` (slowest first, C order:
    /// the last dimension is contiguous); values.size() must equal their product.
    void write(const std::string& name, std::span<const double> values,
               std::span<const std::size_t> dims);

    /// Reads a whole dataset (any rank, C order). IoError if it is missing or of another
    /// type class (a float read as an integer or the reverse, a signed read as unsigned).
    std::vector<double> read_double(const std::string& name) const;
    std::vector<std::int64_t> read_int64(const std::string& name) const;
    std::vector<std::uint64_t> read_uint64(const std::string& name) const;
    /// Dimensions of dataset `name`, slowest first.
    std::vector<std::size_t> dimensions(const std::string& name) const;

    /// Attributes on the object `object` ("/" for the file, or a group or dataset path).
    void write_attribute(const std::string& object, const std::string& name,
                         const std::string& value);
    void write_attribute(const std::string& object, const std::string& name, std::int64_t value);
    void write_attribute(const std::string& object, const std::string& name, double value);
    std::string read_string_attribute(const std::string& object, const std::string& name) const;
    std::int64_t read_int_attribute(const std::string& object, const std::string& name) const;
    double read_double_attribute(const std::string& object, const std::string& name) const;

  private:
    Hdf5File(std::filesystem::path path, std::filesystem::path open_path, hid_t file,
             bool writable);
    void close_quietly() noexcept;
    [[noreturn]] void fail(const std::string& what) const;
    void require_writable(const std::string& what) const;
    void write_raw(const std::string& name, hid_t type, const void* data,
                   std::span<const std::size_t> dims);
    void write_scalar_attribute(const std::string& object, const std::string& name, hid_t type,
                                const void* value);
    void read_scalar_attribute(const std::string& object, const std::string& name,
                               H5T_class_t type_class, hid_t memory_type, void* value) const;
    template <class T>
    std::vector<T> read_raw(const std::string& name, hid_t memory_type, H5T_class_t type_class,
                            int sign) const;

    std::filesystem::path m_path;      ///< final path
    std::filesystem::path m_open_path; ///< the file HDF5 has open (path.tmp while creating)
    hid_t m_file = H5I_INVALID_HID;
    bool m_writable = false;
};

} // namespace fibershear
