#pragma once
/// \file Schedule.hpp
/// The simulation clock and the schedules that say when an output fires, after Oceananigans'
/// IterationInterval, TimeInterval and WallTimeInterval (src/Utils/schedules.jl): every N steps,
/// every strain interval, every wall-clock interval.

#include <cmath>
#include <limits>

namespace fibershear {

/// Where the run is: steps done and the strain gamma_dot t reached (= step dt, computed as a
/// product so that it does not drift with the step count).
struct Clock {
    long step = 0;   ///< steps done
    double dt = 0.0; ///< time step, 1/gamma_dot

    double strain() const { return static_cast<double>(step) * dt; }
};

/// When an output fires. `due` asks after a step; `fired` records that it fired.
class Schedule {
  public:
    enum class Kind { never, steps, strain, wall_seconds };

    static Schedule never() { return Schedule(Kind::never, 0.0); }
    /// Every `n` steps (n below 1 counts as 1).
    static Schedule every_steps(long n) {
        return Schedule(Kind::steps, static_cast<double>(n < 1 ? 1 : n));
    }
    /// At the first step at or past each multiple of `interval` > 0 (strain).
    static Schedule every_strain(double interval) { return Schedule(Kind::strain, interval); }
    /// At the first step at least `seconds` > 0 of wall time after the last firing.
    static Schedule every_wall_seconds(double seconds) {
        return Schedule(Kind::wall_seconds, seconds);
    }

    Kind kind() const { return m_kind; }
    double interval() const { return m_interval; }

    /// Whether to fire now; `wall` is the wall time in seconds since the run started.
    bool due(const Clock& clock, double wall) const {
        switch (m_kind) {
        case Kind::never:
            return false;
        case Kind::steps:
            return clock.step % static_cast<long>(m_interval) == 0;
        case Kind::strain:
            // Round-off tolerance: strain = step dt lands on k interval to a few ulps.
            return clock.strain() >= m_next - 1e-6 * clock.dt;
        case Kind::wall_seconds:
            return wall >= m_next;
        }
        return false;
    }

    /// Records a firing at `clock` and `wall`: the next strain actuation is the next multiple
    /// of the interval past the current strain (skipping any that one step jumped over).
    void fired(const Clock& clock, double wall) {
        if (m_kind == Kind::strain) {
            const double k = std::floor((clock.strain() + 1e-6 * clock.dt) / m_interval);
            m_next = (k + 1.0) * m_interval;
        } else if (m_kind == Kind::wall_seconds) {
            m_next = wall + m_interval;
        }
    }

  private:
    Schedule(Kind kind, double interval)
        : m_kind(kind), m_interval(interval), m_next(kind == Kind::never ? 0.0 : interval) {}

    Kind m_kind;
    double m_interval;
    double m_next; ///< next strain (strain kind) or wall time (wall kind) to fire at
};

} // namespace fibershear
