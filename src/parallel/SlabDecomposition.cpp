#include "parallel/SlabDecomposition.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fibershear {

IndexRange split_evenly(int n, int parts, int part) {
    if (n < 0 || parts < 1 || part < 0 || part >= parts) {
        throw std::invalid_argument("split_evenly: need n >= 0, parts >= 1, 0 <= part < parts");
    }
    const int base = n / parts;
    const int extra = n % parts;
    return {part * base + std::min(part, extra), base + (part < extra ? 1 : 0)};
}

int SlabDecomposition::max_ranks(int nx, int nz) {
    return std::min(nz, nx / 2 + 1);
}

SlabDecomposition::SlabDecomposition(int nx, int nz, int ranks, int rank)
    : m_nx(nx), m_nz(nz), m_ranks(ranks), m_rank(rank) {
    if (nx < 1 || nz < 1) {
        throw std::invalid_argument("SlabDecomposition: nx and nz must be >= 1");
    }
    if (ranks < 1 || rank < 0 || rank >= ranks) {
        throw std::invalid_argument("SlabDecomposition: need ranks >= 1 and 0 <= rank < ranks");
    }
    if (ranks > max_ranks(nx, nz)) {
        throw std::invalid_argument(
            "SlabDecomposition: " + std::to_string(ranks) +
            " ranks for nx = " + std::to_string(nx) + ", nz = " + std::to_string(nz) +
            ": a z-slab decomposition needs P <= min(nz, nx/2 + 1) = " +
            std::to_string(max_ranks(nx, nz)) +
            " (every rank one z cell and one kx mode; more ranks need pencils)");
    }
    m_z.reserve(static_cast<std::size_t>(ranks));
    m_kx.reserve(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
        m_z.push_back(split_evenly(nz, ranks, r));
        m_kx.push_back(split_evenly(modes_x(), ranks, r));
    }
}

} // namespace fibershear
