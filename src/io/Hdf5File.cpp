#include "io/Hdf5File.hpp"

#include "core/Error.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <system_error>
#include <utility>

namespace fibershear {

namespace {

/// HDF5 prints its error stack to stderr by default; we report through IoError instead.
void silence_hdf5_errors() {
    static const bool done = [] {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        return true;
    }();
    (void)done;
}

/// Closes an HDF5 handle with `closer` at the end of a scope.
class Handle {
  public:
    Handle(hid_t id, herr_t (*closer)(hid_t)) : m_id(id), m_closer(closer) {}
    Handle(Handle&& other) noexcept
        : m_id(std::exchange(other.m_id, H5I_INVALID_HID)), m_closer(other.m_closer) {}
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle& operator=(Handle&&) = delete;
    ~Handle() {
        if (m_id >= 0) {
            m_closer(m_id);
        }
    }
    hid_t get() const { return m_id; }
    bool valid() const { return m_id >= 0; }

  private:
    hid_t m_id;
    herr_t (*m_closer)(hid_t);
};

std::filesystem::path temporary_of(const std::filesystem::path& path) {
    return std::filesystem::path(path.string() + ".tmp");
}

/// Link-creation property list that creates missing intermediate groups.
Handle intermediate_groups() {
    Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    if (lcpl.valid()) {
        H5Pset_create_intermediate_group(lcpl.get(), 1);
    }
    return lcpl;
}

/// Flushes a file's data to the disk (HDF5 stops at the operating system's cache).
bool sync_to_disk(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) {
        return false;
    }
    const bool ok = ::fsync(fd) == 0;
    return ::close(fd) == 0 && ok;
}

} // namespace

Hdf5File::Hdf5File(std::filesystem::path path, std::filesystem::path open_path, hid_t file,
                   bool writable)
    : m_path(std::move(path)), m_open_path(std::move(open_path)), m_file(file),
      m_writable(writable) {}

Hdf5File Hdf5File::open_read(const std::filesystem::path& path) {
    silence_hdf5_errors();
    if (!std::filesystem::exists(path)) {
        throw IoError("cannot open HDF5 file '" + path.string() + "': no such file");
    }
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) {
        throw IoError("cannot open HDF5 file '" + path.string() +
                      "': not a valid HDF5 file (damaged or truncated?)");
    }
    return Hdf5File(path, path, file, false);
}

Hdf5File Hdf5File::create(const std::filesystem::path& path) {
    silence_hdf5_errors();
    const std::filesystem::path tmp = temporary_of(path);
    const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) {
        throw IoError("cannot create HDF5 file '" + tmp.string() +
                      "' (missing directory, no permission or no space?)");
    }
    return Hdf5File(path, tmp, file, true);
}

Hdf5File::Hdf5File(Hdf5File&& other) noexcept
    : m_path(std::move(other.m_path)), m_open_path(std::move(other.m_open_path)),
      m_file(std::exchange(other.m_file, H5I_INVALID_HID)), m_writable(other.m_writable) {}

Hdf5File& Hdf5File::operator=(Hdf5File&& other) noexcept {
    if (this != &other) {
        close_quietly();
        m_path = std::move(other.m_path);
        m_open_path = std::move(other.m_open_path);
        m_file = std::exchange(other.m_file, H5I_INVALID_HID);
        m_writable = other.m_writable;
    }
    return *this;
}

Hdf5File::~Hdf5File() {
    close_quietly();
}

void Hdf5File::close_quietly() noexcept {
    if (m_file < 0) {
        return;
    }
    H5Fclose(m_file);
    m_file = H5I_INVALID_HID;
    if (m_writable) {
        std::error_code ignored;
        std::filesystem::remove(m_open_path, ignored);
    }
}

void Hdf5File::fail(const std::string& what) const {
    throw IoError("HDF5 file '" + m_path.string() + "': " + what);
}

void Hdf5File::require_writable(const std::string& what) const {
    if (m_file < 0) {
        fail(what + ": the file is closed");
    }
    if (!m_writable) {
        fail(what + ": the file is open for reading only");
    }
}

void Hdf5File::commit() {
    require_writable("commit");
    const bool flushed = H5Fflush(m_file, H5F_SCOPE_GLOBAL) >= 0;
    const bool closed = H5Fclose(m_file) >= 0;
    m_file = H5I_INVALID_HID;
    std::error_code ec;
    if (!flushed || !closed || !sync_to_disk(m_open_path)) {
        std::filesystem::remove(m_open_path, ec);
        fail("could not write '" + m_open_path.string() + "' to disk (full disk?)");
    }
    std::filesystem::rename(m_open_path, m_path, ec);
    if (ec) {
        std::error_code ignored;
        std::filesystem::remove(m_open_path, ignored);
        fail("could not rename '" + m_open_path.string() + "': " + ec.message());
    }
}

void Hdf5File::create_group(const std::string& name) {
    require_writable("create group '" + name + "'");
    const Handle lcpl = intermediate_groups();
    const Handle group(H5Gcreate2(m_file, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                       H5Gclose);
    if (!group.valid()) {
        fail("cannot create group '" + name + "' (exists already?)");
    }
}

bool Hdf5File::exists(const std::string& name) const {
    if (m_file < 0) {
        fail("exists('" + name + "'): the file is closed");
    }
    if (name == "/") {
        return true;
    }
    // H5Lexists needs every parent to exist: walk the path one component at a time.
    std::string prefix;
    std::size_t start = (!name.empty() && name[0] == '/') ? 1 : 0;
    if (start == 1) {
        prefix = "/";
    }
    while (start <= name.size()) {
        const std::size_t end = std::min(name.find('/', start), name.size());
        prefix += name.substr(start, end - start);
        if (H5Lexists(m_file, prefix.c_str(), H5P_DEFAULT) <= 0) {
            return false;
        }
        prefix += "/";
        start = end + 1;
    }
    return true;
}

void Hdf5File::write_raw(const std::string& name, hid_t type, const void* data,
                         std::span<const std::size_t> dims) {
    require_writable("write dataset '" + name + "'");
    std::vector<hsize_t> extent(dims.begin(), dims.end());
    const Handle space(H5Screate_simple(static_cast<int>(extent.size()), extent.data(), nullptr),
                       H5Sclose);
    const Handle lcpl = intermediate_groups();
    const Handle set(
        H5Dcreate2(m_file, name.c_str(), type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
        H5Dclose);
    if (!space.valid() || !set.valid()) {
        fail("cannot create dataset '" + name + "' (exists already?)");
    }
    if (H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
        fail("cannot write dataset '" + name + "' (full disk?)");
    }
}

void Hdf5File::write(const std::string& name, std::span<const double> values) {
    const std::size_t dims[1] = {values.size()};
    write_raw(name, H5T_NATIVE_DOUBLE, values.data(), dims);
}

void Hdf5File::write(const std::string& name, std::span<const std::int64_t> values) {
    const std::size_t dims[1] = {values.size()};
    write_raw(name, H5T_NATIVE_INT64, values.data(), dims);
}

void Hdf5File::write(const std::string& name, std::span<const std::uint64_t> values) {
    const std::size_t dims[1] = {values.size()};
    write_raw(name, H5T_NATIVE_UINT64, values.data(), dims);
}

void Hdf5File::write(const std::string& name, std::span<const double> values,
                     std::span<const std::size_t> dims) {
    std::size_t product = 1;
    for (const std::size_t d : dims) {
        product *= d;
    }
    if (product != values.size()) {
        fail("dataset '" + name + "': " + std::to_string(values.size()) +
             " values do not fill the given dimensions (" + std::to_string(product) + ")");
    }
    write_raw(name, H5T_NATIVE_DOUBLE, values.data(), dims);
}

std::vector<std::size_t> Hdf5File::dimensions(const std::string& name) const {
    if (m_file < 0 || !exists(name)) {
        fail("no dataset '" + name + "'");
    }
    const Handle set(H5Dopen2(m_file, name.c_str(), H5P_DEFAULT), H5Dclose);
    const Handle space(set.valid() ? H5Dget_space(set.get()) : H5I_INVALID_HID, H5Sclose);
    const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (rank < 0) {
        fail("cannot read the shape of dataset '" + name + "' (damaged file?)");
    }
    std::vector<hsize_t> extent(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(space.get(), extent.data(), nullptr);
    return {extent.begin(), extent.end()};
}

template <class T>
std::vector<T> Hdf5File::read_raw(const std::string& name, hid_t memory_type,
                                  H5T_class_t type_class, int sign) const {
    std::size_t count = 1;
    for (const std::size_t d : dimensions(name)) {
        count *= d;
    }
    const Handle set(H5Dopen2(m_file, name.c_str(), H5P_DEFAULT), H5Dclose);
    const Handle type(H5Dget_type(set.get()), H5Tclose);
    if (!type.valid() || H5Tget_class(type.get()) != type_class ||
        (type_class == H5T_INTEGER && H5Tget_sign(type.get()) != sign)) {
        fail("dataset '" + name + "' has another type than the one read");
    }
    std::vector<T> values(count);
    if (count > 0 &&
        H5Dread(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
        fail("cannot read dataset '" + name + "' (damaged or truncated file?)");
    }
    return values;
}

std::vector<double> Hdf5File::read_double(const std::string& name) const {
    return read_raw<double>(name, H5T_NATIVE_DOUBLE, H5T_FLOAT, 0);
}

std::vector<std::int64_t> Hdf5File::read_int64(const std::string& name) const {
    return read_raw<std::int64_t>(name, H5T_NATIVE_INT64, H5T_INTEGER, H5T_SGN_2);
}

std::vector<std::uint64_t> Hdf5File::read_uint64(const std::string& name) const {
    return read_raw<std::uint64_t>(name, H5T_NATIVE_UINT64, H5T_INTEGER, H5T_SGN_NONE);
}

void Hdf5File::write_attribute(const std::string& object, const std::string& name,
                               const std::string& value) {
    require_writable("write attribute '" + name + "'");
    const Handle obj(H5Oopen(m_file, object.c_str(), H5P_DEFAULT), H5Oclose);
    const Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1));
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    const Handle attr(obj.valid() ? H5Acreate2(obj.get(), name.c_str(), type.get(), space.get(),
                                               H5P_DEFAULT, H5P_DEFAULT)
                                  : H5I_INVALID_HID,
                      H5Aclose);
    // An empty string is stored as one NUL byte and read back as "".
    const std::string stored = value.empty() ? std::string(1, '\0') : value;
    if (!attr.valid() || H5Awrite(attr.get(), type.get(), stored.data()) < 0) {
        fail("cannot write attribute '" + name + "' on '" + object + "'");
    }
}

void Hdf5File::write_scalar_attribute(const std::string& object, const std::string& name,
                                      hid_t type, const void* value) {
    require_writable("write attribute '" + name + "'");
    const Handle obj(H5Oopen(m_file, object.c_str(), H5P_DEFAULT), H5Oclose);
    const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    const Handle attr(obj.valid() ? H5Acreate2(obj.get(), name.c_str(), type, space.get(),
                                               H5P_DEFAULT, H5P_DEFAULT)
                                  : H5I_INVALID_HID,
                      H5Aclose);
    if (!attr.valid() || H5Awrite(attr.get(), type, value) < 0) {
        fail("cannot write attribute '" + name + "' on '" + object + "'");
    }
}

void Hdf5File::write_attribute(const std::string& object, const std::string& name,
                               std::int64_t value) {
    write_scalar_attribute(object, name, H5T_NATIVE_INT64, &value);
}

void Hdf5File::write_attribute(const std::string& object, const std::string& name, double value) {
    write_scalar_attribute(object, name, H5T_NATIVE_DOUBLE, &value);
}

std::string Hdf5File::read_string_attribute(const std::string& object,
                                            const std::string& name) const {
    if (m_file < 0 || H5Aexists_by_name(m_file, object.c_str(), name.c_str(), H5P_DEFAULT) <= 0) {
        fail("no attribute '" + name + "' on '" + object + "'");
    }
    const Handle attr(
        H5Aopen_by_name(m_file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const Handle type(H5Aget_type(attr.get()), H5Tclose);
    if (!type.valid() || H5Tget_class(type.get()) != H5T_STRING) {
        fail("attribute '" + name + "' on '" + object + "' is not a string");
    }
    if (H5Tis_variable_str(type.get()) > 0) {
        char* text = nullptr;
        if (H5Aread(attr.get(), type.get(), &text) < 0 || text == nullptr) {
            fail("cannot read attribute '" + name + "' on '" + object + "'");
        }
        std::string value(text);
        H5free_memory(text);
        return value;
    }
    std::string value(H5Tget_size(type.get()), '\0');
    if (H5Aread(attr.get(), type.get(), value.data()) < 0) {
        fail("cannot read attribute '" + name + "' on '" + object + "'");
    }
    value.resize(value.find('\0') == std::string::npos ? value.size() : value.find('\0'));
    return value;
}

void Hdf5File::read_scalar_attribute(const std::string& object, const std::string& name,
                                     H5T_class_t type_class, hid_t memory_type, void* value) const {
    if (m_file < 0 || H5Aexists_by_name(m_file, object.c_str(), name.c_str(), H5P_DEFAULT) <= 0) {
        fail("no attribute '" + name + "' on '" + object + "'");
    }
    const Handle attr(
        H5Aopen_by_name(m_file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const Handle type(H5Aget_type(attr.get()), H5Tclose);
    const Handle space(H5Aget_space(attr.get()), H5Sclose);
    if (!type.valid() || H5Tget_class(type.get()) != type_class || !space.valid() ||
        H5Sget_simple_extent_npoints(space.get()) != 1 ||
        H5Aread(attr.get(), memory_type, value) < 0) {
        fail("attribute '" + name + "' on '" + object + "' is not a readable " +
             (type_class == H5T_FLOAT ? "real" : "integer"));
    }
}

std::int64_t Hdf5File::read_int_attribute(const std::string& object,
                                          const std::string& name) const {
    std::int64_t value = 0;
    read_scalar_attribute(object, name, H5T_INTEGER, H5T_NATIVE_INT64, &value);
    return value;
}

double Hdf5File::read_double_attribute(const std::string& object, const std::string& name) const {
    double value = 0.0;
    read_scalar_attribute(object, name, H5T_FLOAT, H5T_NATIVE_DOUBLE, &value);
    return value;
}

} // namespace fibershear
