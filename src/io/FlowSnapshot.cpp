#include "io/FlowSnapshot.hpp"

#include "core/Error.hpp"
#include "io/Hdf5File.hpp"
#include "io/Output.hpp"

#include <cstdio>
#include <sstream>
#include <system_error>
#include <utility>

namespace fibershear {

void velocity_at_centers(const FaceXField& u, const FaceYField& v, const FaceZField& w,
                         std::vector<double>& uc, std::vector<double>& vc,
                         std::vector<double>& wc) {
    const int nx = u.ni();
    const int ny = u.nj();
    const int nz = u.nk();
#pragma omp parallel for
    for (int k = 0; k < nz; ++k) {
        const int kp = (k + 1) % nz;
        for (int j = 0; j < ny; ++j) {
            for (int i = 0; i < nx; ++i) {
                const int ip = (i + 1) % nx;
                const std::size_t c =
                    (static_cast<std::size_t>(k) * ny + static_cast<std::size_t>(j)) * nx + i;
                uc[c] = 0.5 * (u(i, j, k) + u(ip, j, k));
                vc[c] = 0.5 * (v(i, j, k) + v(i, j + 1, k));
                wc[c] = 0.5 * (w(i, j, k) + w(i, j, kp));
            }
        }
    }
}

namespace {

std::string index_name(const char* stem, int index, const char* extension) {
    char name[64];
    std::snprintf(name, sizeof name, "%s_%06d.%s", stem, index, extension);
    return name;
}

} // namespace

FlowSnapshotWriter::FlowSnapshotWriter(std::filesystem::path directory, const StaggeredGrid& grid,
                                       std::vector<SnapshotEntry> entries)
    : m_directory(std::move(directory)), m_cells(grid.cells()), m_dx(grid.dx()),
      m_entries(std::move(entries)) {
    std::error_code ec;
    std::filesystem::create_directories(m_directory, ec);
    if (ec) {
        throw IoError("cannot create snapshot directory '" + m_directory.string() +
                      "': " + ec.message());
    }
    const std::size_t n = static_cast<std::size_t>(grid.cell_count());
    m_u.assign(n, 0.0);
    m_v.assign(n, 0.0);
    m_w.assign(n, 0.0);
    m_p.assign(n, 0.0);
}

std::string FlowSnapshotWriter::grid_xml(const SnapshotEntry& entry,
                                         const std::string& indent) const {
    const std::string h5 = index_name("flow", entry.index, "h5");
    std::ostringstream dims;
    dims << m_cells[2] << " " << m_cells[1] << " " << m_cells[0];
    const std::string origin = format_number(0.5 * m_dx);
    const std::string spacing = format_number(m_dx);
    const auto data_item = [&](const std::string& set, const std::string& in) {
        return in + "<DataItem Dimensions=\"" + dims.str() +
               "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5 + ":/" + set +
               "</DataItem>\n";
    };
    std::ostringstream x;
    x << indent << "<Grid Name=\"flow_" << entry.index << "\" GridType=\"Uniform\">\n"
      << indent << "  <Time Value=\"" << format_number(entry.strain) << "\"/>\n"
      << indent << "  <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << dims.str()
      << "\"/>\n"
      << indent << "  <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << indent << "    <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" "
      << "Precision=\"8\" Format=\"XML\">" << origin << " " << origin << " " << origin
      << "</DataItem>\n"
      << indent << "    <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" "
      << "Precision=\"8\" Format=\"XML\">" << spacing << " " << spacing << " " << spacing
      << "</DataItem>\n"
      << indent << "  </Geometry>\n";
    for (const char* name : {"u", "v", "w", "p"}) {
        x << indent << "  <Attribute Name=\"" << name
          << "\" AttributeType=\"Scalar\" Center=\"Node\">\n"
          << data_item(name, indent + "    ") << indent << "  </Attribute>\n";
    }
    x << indent << "  <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n"
      << indent << "    <DataItem ItemType=\"Function\" Function=\"JOIN($0, $1, $2)\" "
      << "Dimensions=\"" << dims.str() << " 3\">\n"
      << data_item("u", indent + "      ") << data_item("v", indent + "      ")
      << data_item("w", indent + "      ") << indent << "    </DataItem>\n"
      << indent << "  </Attribute>\n"
      << indent << "</Grid>\n";
    return x.str();
}

std::filesystem::path FlowSnapshotWriter::write(const FaceXField& u, const FaceYField& v,
                                                const FaceZField& w, const CenterField& p,
                                                double strain) {
    const SnapshotEntry entry{m_entries.empty() ? 0 : m_entries.back().index + 1, strain};
    velocity_at_centers(u, v, w, m_u, m_v, m_w);
    const int nx = m_cells[0];
    const int ny = m_cells[1];
    const int nz = m_cells[2];
#pragma omp parallel for
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            for (int i = 0; i < nx; ++i) {
                m_p[(static_cast<std::size_t>(k) * ny + static_cast<std::size_t>(j)) * nx + i] =
                    p(i, j, k);
            }
        }
    }

    std::filesystem::path h5 = m_directory / index_name("flow", entry.index, "h5");
    {
        Hdf5File file = Hdf5File::create(h5);
        const std::size_t dims[3] = {static_cast<std::size_t>(nz), static_cast<std::size_t>(ny),
                                     static_cast<std::size_t>(nx)};
        file.write("u", m_u, dims);
        file.write("v", m_v, dims);
        file.write("w", m_w, dims);
        file.write("p", m_p, dims);
        file.write_attribute("/", "strain", strain);
        file.write_attribute("/", "index", std::int64_t{entry.index});
        file.write_attribute("/", "dx", m_dx);
        file.commit();
    }
    m_entries.push_back(entry);

    const std::string header = "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
                               "<Xdmf Version=\"2.0\">\n  <Domain>\n";
    const std::string footer = "  </Domain>\n</Xdmf>\n";
    write_file_atomic(m_directory / index_name("flow", entry.index, "xmf"),
                      header + grid_xml(entry, "    ") + footer);
    std::string collection = header + "    <Grid Name=\"flow\" GridType=\"Collection\" "
                                      "CollectionType=\"Temporal\">\n";
    for (const SnapshotEntry& e : m_entries) {
        collection += grid_xml(e, "      ");
    }
    collection += "    </Grid>\n" + footer;
    write_file_atomic(m_directory / "flow.xmf", collection);
    return h5;
}

} // namespace fibershear
