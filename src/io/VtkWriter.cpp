#include "io/VtkWriter.hpp"

#include "core/Error.hpp"
#include "io/Output.hpp"

#include <bit>
#include <cstdint>
#include <cstdio>
#include <system_error>
#include <utility>

namespace fibershear {

std::string base64_encode(const unsigned char* data, std::size_t size) {
    static constexpr char alphabet[] =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((size + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < size; i += 3) {
        const std::uint32_t w = (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) |
                                std::uint32_t{data[i + 2]};
        out += alphabet[(w >> 18) & 63u];
        out += alphabet[(w >> 12) & 63u];
        out += alphabet[(w >> 6) & 63u];
        out += alphabet[w & 63u];
    }
    if (i < size) {
        std::uint32_t w = std::uint32_t{data[i]} << 16;
        if (i + 1 < size) {
            w |= std::uint32_t{data[i + 1]} << 8;
        }
        out += alphabet[(w >> 18) & 63u];
        out += alphabet[(w >> 12) & 63u];
        out += (i + 1 < size) ? alphabet[(w >> 6) & 63u] : '=';
        out += '=';
    }
    return out;
}

namespace {

template <class T> const char* vtk_type_name();
template <> const char* vtk_type_name<double>() {
    return "Float64";
}
template <> const char* vtk_type_name<std::int32_t>() {
    return "Int32";
}
template <> const char* vtk_type_name<std::int64_t>() {
    return "Int64";
}

std::string ascii_value(double v) {
    return format_number(v);
}
std::string ascii_value(std::int32_t v) {
    return std::to_string(v);
}
std::string ascii_value(std::int64_t v) {
    return std::to_string(v);
}

/// One <DataArray> element with its values (components interleaved).
template <class T>
void append_array(std::string& out, const char* name, int components, const std::vector<T>& values,
                  VtkEncoding encoding, const char* indent) {
    out += indent;
    out += "<DataArray type=\"";
    out += vtk_type_name<T>();
    out += "\" Name=\"";
    out += name;
    out += "\" NumberOfComponents=\"" + std::to_string(components) + "\" format=\"";
    out += encoding == VtkEncoding::ascii ? "ascii" : "binary";
    out += "\">\n";
    out += indent;
    out += "  ";
    if (encoding == VtkEncoding::ascii) {
        for (std::size_t i = 0; i < values.size(); ++i) {
            if (i > 0) {
                out += (i % 12 == 0) ? "\n  " + std::string(indent) : " ";
            }
            out += ascii_value(values[i]);
        }
    } else {
        // Uncompressed inline binary: the byte count (UInt64) and the raw bytes, encoded
        // together as one base64 stream.
        const std::uint64_t bytes = values.size() * sizeof(T);
        const auto* head = reinterpret_cast<const unsigned char*>(&bytes);
        const auto* body = reinterpret_cast<const unsigned char*>(values.data());
        std::vector<unsigned char> raw(head, head + sizeof bytes);
        raw.insert(raw.end(), body, body + bytes);
        out += base64_encode(raw.data(), raw.size());
    }
    out += "\n";
    out += indent;
    out += "</DataArray>\n";
}

std::string index_name(int index) {
    char name[64];
    std::snprintf(name, sizeof name, "fibers_%06d.vtp", index);
    return name;
}

} // namespace

std::string fibers_to_vtp(const FiberSet& fibers, VtkEncoding encoding) {
    const int n = fibers.count();
    const int np = fibers.points_per_fiber();
    const std::size_t total = fibers.total_points();
    std::vector<double> points(3 * total), velocity(3 * total), tension(total);
    std::vector<std::int32_t> point_fiber(total), cell_fiber(static_cast<std::size_t>(n));
    std::vector<std::int64_t> connectivity(total), offsets(static_cast<std::size_t>(n));
    const bool has_tension = fibers.tension.size() == static_cast<std::size_t>(n) * (np - 1);
    for (int f = 0; f < n; ++f) {
        cell_fiber[f] = f;
        offsets[f] = static_cast<std::int64_t>(f + 1) * np;
        for (int p = 0; p < np; ++p) {
            const std::size_t i = fibers.index(f, p);
            points[3 * i] = fibers.position.x[i];
            points[3 * i + 1] = fibers.position.y[i];
            points[3 * i + 2] = fibers.position.z[i];
            velocity[3 * i] = fibers.velocity.x[i];
            velocity[3 * i + 1] = fibers.velocity.y[i];
            velocity[3 * i + 2] = fibers.velocity.z[i];
            point_fiber[i] = f;
            connectivity[i] = static_cast<std::int64_t>(i);
            if (has_tension) {
                // Half-point h = p - 1/2 of fiber f is tension[f (np-1) + p - 1].
                const std::size_t base = static_cast<std::size_t>(f) * (np - 1);
                const double left = p > 0 ? fibers.tension[base + p - 1] : 0.0;
                const double right = p < np - 1 ? fibers.tension[base + p] : 0.0;
                tension[i] = 0.5 * (left + right);
            }
        }
    }
    const char* order = std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
    std::string out = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" "
                      "byte_order=\"";
    out += order;
    out += "\" header_type=\"UInt64\">\n  <PolyData>\n";
    out += "    <Piece NumberOfPoints=\"" + std::to_string(total) +
           "\" NumberOfVerts=\"0\" NumberOfLines=\"" + std::to_string(n) +
           "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
    out += "      <PointData Scalars=\"fiber\" Vectors=\"velocity\">\n";
    append_array(out, "fiber", 1, point_fiber, encoding, "        ");
    append_array(out, "tension", 1, tension, encoding, "        ");
    append_array(out, "velocity", 3, velocity, encoding, "        ");
    out += "      </PointData>\n      <CellData Scalars=\"fiber\">\n";
    append_array(out, "fiber", 1, cell_fiber, encoding, "        ");
    out += "      </CellData>\n      <Points>\n";
    append_array(out, "Points", 3, points, encoding, "        ");
    out += "      </Points>\n      <Lines>\n";
    append_array(out, "connectivity", 1, connectivity, encoding, "        ");
    append_array(out, "offsets", 1, offsets, encoding, "        ");
    out += "      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    return out;
}

FiberSnapshotWriter::FiberSnapshotWriter(std::filesystem::path directory, VtkEncoding encoding,
                                         std::vector<SnapshotEntry> entries)
    : m_directory(std::move(directory)), m_encoding(encoding), m_entries(std::move(entries)) {
    std::error_code ec;
    std::filesystem::create_directories(m_directory, ec);
    if (ec) {
        throw IoError("cannot create snapshot directory '" + m_directory.string() +
                      "': " + ec.message());
    }
}

std::filesystem::path FiberSnapshotWriter::write(const FiberSet& fibers, double strain) {
    const SnapshotEntry entry{m_entries.empty() ? 0 : m_entries.back().index + 1, strain};
    std::filesystem::path vtp = m_directory / index_name(entry.index);
    write_file_atomic(vtp, fibers_to_vtp(fibers, m_encoding));
    m_entries.push_back(entry);

    std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
                      "  <Collection>\n";
    for (const SnapshotEntry& e : m_entries) {
        pvd += "    <DataSet timestep=\"" + format_number(e.strain) +
               "\" group=\"\" part=\"0\" file=\"" + index_name(e.index) + "\"/>\n";
    }
    pvd += "  </Collection>\n</VTKFile>\n";
    write_file_atomic(m_directory / "fibers.pvd", pvd);
    return vtp;
}

} // namespace fibershear
