#include "io/Trajectories.hpp"

#include "core/Error.hpp"
#include "io/Output.hpp"

#include <system_error>
#include <utility>

namespace fibershear {

TrajectoryWriter::TrajectoryWriter(std::filesystem::path path, bool append)
    : m_path(std::move(path)) {
    std::error_code ec;
    const bool has_content = append && std::filesystem::exists(m_path, ec) &&
                             std::filesystem::file_size(m_path, ec) > 0 && !ec;
    m_out.open(m_path, append ? std::ios::app : std::ios::trunc);
    if (!m_out) {
        throw IoError("cannot open " + m_path.string() + " for writing");
    }
    if (!has_content) {
        m_out << header << '\n' << std::flush;
        if (!m_out) {
            throw IoError("cannot write " + m_path.string());
        }
    }
}

void TrajectoryWriter::write(const FiberSet& fibers, double strain) {
    m_rows.clear();
    const std::string strain_text = format_number(strain);
    for (int f = 0; f < fibers.count(); ++f) {
        const Vec3 c = fibers.center(f);
        const Vec3 e = fibers.end_to_end(f);
        const double length = norm(e);
        const Vec3 p = length > 0.0 ? e / length : Vec3{};
        m_rows += strain_text;
        m_rows += ',';
        m_rows += std::to_string(f);
        for (const double v : {c.x, c.y, c.z, p.x, p.y, p.z, length}) {
            m_rows += ',';
            m_rows += format_number(v);
        }
        m_rows += '\n';
    }
    m_out << m_rows << std::flush;
    if (!m_out) {
        throw IoError("cannot write " + m_path.string() + " (full disk?)");
    }
}

} // namespace fibershear
