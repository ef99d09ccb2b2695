#!/usr/bin/env python3
"""Predicted cost of one time step across MPI ranks (docs/scaling.md, "Predicted scaling").

A model, not a measurement: the compute constants are this code's measured single-thread
costs on the development machine (docs/performance.md), the on-node all-to-all bandwidth was
measured there with 2 ranks, and the network is a stated one (--network-bandwidth,
--latency). Per step and rank, with P ranks of T threads each:

  compute     (cells c_cell + points c_point + segments c_segment) / (P T e)
              + the pairs with ghost fibers (half a segment's work each);
  transposes  8 (slabs: one all-to-all each way for each of the four FFT-tridiagonal solves)
              or 16 (pencils: two each way, over sqrt(P) ranks) of
              (ranks - 1) latency + bytes sent / bandwidth per rank,
              bytes sent = 16 (nx/2 + 1) ny nz / P x (ranks - 1) / ranks;
  halos       the flow's z planes (DistributedFlow, docs/scaling.md), two planes of u and u*
              for the interpolation and of both spreads' reverse sums, and the ghost fibers
              (position, velocity and force of every point of each fiber whose reach crosses
              the rank's faces), over the bandwidth per rank.

Standard library only. `python3 tools/scaling_model.py` prints the tables of docs/scaling.md.
"""

import argparse
import math

# Measured, 1 thread, paper-size bench (docs/performance.md, "Before and after" and "The fiber
# solve"): the flow step per cell; both spreads, the interpolation and the fiber solve per
# point; the interactions per segment (the rest of the measured whole step, 106.7 ms).
C_CELL = 42e-9
C_POINT = (217 + 77 + 88) * 1e-9
C_SEGMENT = 54e-9
# MPI_Alltoall on the development machine, 2 ranks, MB messages: bytes sent per rank per s.
ON_NODE_BANDWIDTH = 3.6e9


class Case:
    def __init__(self, name, cells, fibers, points, reach, dt):
        self.name = name
        self.nx, self.ny, self.nz = cells
        self.fibers = fibers
        self.points = points
        self.reach = reach  # cells from a fiber's centre to the farthest point it acts on
        self.dt = dt

    def serial_step(self):
        cells = self.nx * self.ny * self.nz
        return (cells * C_CELL + self.fibers * self.points * C_POINT +
                self.fibers * (self.points - 1) * C_SEGMENT)


def step(case, nodes, ranks_per_node, threads, efficiency, network, latency, pencils):
    """(compute, transposes, halos, total) seconds per step, or None where the decomposition
    does not fit (slabs need P <= min(nz, nx/2 + 1))."""
    p = nodes * ranks_per_node
    if not pencils and p > min(case.nz, case.nx // 2 + 1):
        return None
    bandwidth = ON_NODE_BANDWIDTH if nodes == 1 else network / ranks_per_node
    speed = threads * efficiency
    compute = case.serial_step() / p / speed
    if p == 1:
        return compute, 0.0, 0.0, compute
    complex_field = 16.0 * (case.nx // 2 + 1) * case.ny * case.nz
    planes = (8.0 * (2 * (case.nx + 2) * (4 * case.ny + 9) + 2 * case.nx * case.ny) +
              4 * 3 * case.nx * case.ny * 8.0 * 2)
    if pencils:
        q = math.sqrt(p)
        transposes = 16 * ((q - 1) * latency + complex_field / p * (q - 1) / q / bandwidth)
        ty, tz = case.ny / q, case.nz / q
        ghosts = case.fibers / p * ((ty + 2 * case.reach) * (tz + 2 * case.reach) / (ty * tz) - 1)
        planes *= (1 + case.nz / case.ny) / q
    else:
        transposes = 8 * ((p - 1) * latency + complex_field / p * (p - 1) / p / bandwidth)
        ghosts = case.fibers * min(1.0, 2.0 * case.reach / case.nz + 1.0 / p) - case.fibers / p
    ghost_bytes = ghosts * case.points * 3 * 8 * 3
    halos = 4 * latency + (planes + ghost_bytes) / bandwidth
    compute += ghosts * (case.points - 1) * C_SEGMENT * 0.5 / speed
    return compute, transposes, halos, compute + transposes + halos


def table(case, args):
    serial = case.serial_step()
    print("%s: %d x %d x %d cells, %d fibers of %d points; serial %.1f ms per step, %.0f s "
          "per strain unit at dt = %g\n" % (case.name, case.nx, case.ny, case.nz, case.fibers,
                                            case.points, 1e3 * serial, serial / case.dt,
                                            case.dt))
    print("| nodes | ranks | slabs (ms) | pencils (ms) | best: compute / transposes / halos (ms)"
          " | best | s per strain | speed-up per core |")
    print("|---|---|---|---|---|---|---|---|")
    for nodes in args.nodes:
        options = {}
        for pencils in (False, True):
            options[pencils] = step(case, nodes, args.ranks_per_node, args.threads,
                                    args.efficiency, args.network_bandwidth, args.latency,
                                    pencils)
        best = min((o for o in options.values() if o), key=lambda o: o[3])
        kind = "slabs" if options[False] is best else "pencils"
        print("| %d | %d | %s | %.2f | %.2f / %.2f / %.2f | %s | %.0f | %.2f |" % (
            nodes, nodes * args.ranks_per_node,
            "%.2f" % (1e3 * options[False][3]) if options[False] else "-",
            1e3 * options[True][3], 1e3 * best[0], 1e3 * best[1], 1e3 * best[2], kind,
            best[3] / case.dt, serial / best[3] / (nodes * args.ranks_per_node * args.threads)))
    print()


def weak_table(args):
    """The paper's case on one node, its box grown in x and z with the node count (cells and
    fibers per rank fixed): the step time should stay flat."""
    print("Weak scaling: the paper-size case per node, the box grown in x and z (cells and "
          "fibers per rank fixed)\n")
    print("| nodes | ranks | cells | fibers | step (ms) | decomposition | efficiency |")
    print("|---|---|---|---|---|---|---|")
    base = None
    for nodes in args.nodes:
        grow = math.sqrt(nodes)
        case = Case("", (int(round(80 * grow)), 128, int(round(80 * grow))), 9778 * nodes, 17,
                    11, 1e-4)
        options = [o for o in (step(case, nodes, args.ranks_per_node, args.threads,
                                    args.efficiency, args.network_bandwidth, args.latency,
                                    pencils) for pencils in (False, True)) if o]
        best = min(options, key=lambda o: o[3])
        base = base or best[3]
        print("| %d | %d | %d x 128 x %d | %d | %.2f | %s | %.2f |" % (
            nodes, nodes * args.ranks_per_node, case.nx, case.nz, case.fibers, 1e3 * best[3],
            "pencils" if len(options) == 1 or best is options[1] else "slabs", base / best[3]))
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--network-bandwidth", type=float, default=25e9,
                        help="injection bandwidth per node, bytes/s (HDR InfiniBand: 25e9)")
    parser.add_argument("--latency", type=float, default=1.5e-6, help="per message, s")
    parser.add_argument("--ranks-per-node", type=int, default=8)
    parser.add_argument("--threads", type=int, default=8, help="OpenMP threads per rank")
    parser.add_argument("--efficiency", type=float, default=0.75,
                        help="OpenMP efficiency per thread (1.52 on 2 threads measured)")
    parser.add_argument("--nodes", type=int, nargs="+", default=[1, 2, 4, 8, 16, 32, 64, 128])
    args = parser.parse_args()
    # The paper's case: 5 x 8 x 5 L at dx = d = L/16, phi 0.15 at AR 16.
    table(Case("paper size (AR 16)", (80, 128, 80), 9778, 17, 11, 1e-4), args)
    # AR 64 at dx = d in the same box: L = 64 cells, 65 points, phi 0.15; reach L/2 + 1.5 dx +
    # range + skin in cells; dt scaled with dx from the validated 1e-4 (an assumption: no step
    # is validated at AR 64).
    volume = 5 * 8 * 5 * 64.0 ** 3
    fibers = int(0.15 * volume / (math.pi / 4 * 64))
    table(Case("AR 64", (320, 512, 320), fibers, 65, 44, 2.5e-5), args)
    weak_table(args)


if __name__ == "__main__":
    main()
