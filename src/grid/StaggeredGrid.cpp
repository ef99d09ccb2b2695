#include "grid/StaggeredGrid.hpp"

#include <cmath>
#include <stdexcept>

namespace fibershear {

StaggeredGrid::StaggeredGrid(const DomainParams& domain)
    : StaggeredGrid(domain.cells[0], domain.cells[1], domain.cells[2], domain.spacing()) {}

StaggeredGrid::StaggeredGrid(int nx, int ny, int nz, double dx) : m_n{nx, ny, nz}, m_dx(dx) {
    if (nx < 1 || ny < 1 || nz < 1 || !(dx > 0.0)) {
        throw std::invalid_argument("StaggeredGrid: cell counts must be >= 1 and dx > 0");
    }
}

} // namespace fibershear
