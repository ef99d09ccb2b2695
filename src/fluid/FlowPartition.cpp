#include "fluid/FlowPartition.hpp"

#include "core/Error.hpp"

#include <exception>
#include <stdexcept>

namespace fibershear {

namespace {

/// The whole flow on one rank: NavierStokes, its own diagnostics, its own fields as the whole
/// state.
class SerialFlow final : public FlowPartition {
  public:
    SerialFlow(const StaggeredGrid& grid, double reynolds, double dt)
        : m_flow(grid, reynolds, dt) {}

    FractionalStep& flow() override { return m_flow; }
    const FractionalStep& flow() const override { return m_flow; }
    NavierStokes* serial() override { return &m_flow; }
    const NavierStokes* serial() const override { return &m_flow; }
    int z_begin() const override { return 0; }

    double wall_shear_stress() const override { return m_flow.wall_shear_stress(); }
    std::vector<double> mean_profile() const override { return m_flow.mean_profile(); }
    double reynolds_stress() const override { return m_flow.reynolds_stress(); }

    WholeFlowView gather(bool history) const override {
        WholeFlowView view{&m_flow.velocity(), &m_flow.pressure(), {}};
        if (history) {
            for (int c = 0; c < 3; ++c) {
                view.convection[static_cast<std::size_t>(c)] = &m_flow.convection_history(c);
            }
        }
        return view;
    }

    WholeFlowTarget load_target() override {
        WholeFlowTarget target{&m_flow.velocity(), &m_flow.pressure(), {}};
        for (int c = 0; c < 3; ++c) {
            target.convection[static_cast<std::size_t>(c)] = &m_flow.convection_history(c);
        }
        return target;
    }

    void scatter() override {}

  private:
    NavierStokes m_flow;
};

// The kind of error rank 0 met, as the first character of the broadcast text.
constexpr char k_no_error = '-';
constexpr char k_input_error = 'I';
constexpr char k_io_error = 'O';
constexpr char k_instability = 'S';
constexpr char k_other_error = 'E';

} // namespace

void FlowPartition::fill_window(const PredictionView& /*slab*/, VelocityWindow& /*window*/) const {
    throw std::logic_error("FlowPartition::fill_window: the flow is not split over ranks");
}

std::unique_ptr<FlowPartition> SingleRank::make_flow(const StaggeredGrid& grid, double reynolds,
                                                     double dt) const {
    return std::make_unique<SerialFlow>(grid, reynolds, dt);
}

const RunRanks& single_rank() {
    static const SingleRank ranks;
    return ranks;
}

void run_on_root(const RunRanks& ranks, const std::function<void()>& work) {
    if (ranks.size() == 1) {
        work();
        return;
    }
    std::string outcome(1, k_no_error);
    if (ranks.rank() == 0) {
        try {
            work();
        } catch (const InputError& e) {
            outcome = std::string(1, k_input_error) + e.what();
        } catch (const IoError& e) {
            outcome = std::string(1, k_io_error) + e.what();
        } catch (const InstabilityError& e) {
            outcome = std::string(1, k_instability) + e.what();
        } catch (const std::exception& e) {
            outcome = std::string(1, k_other_error) + e.what();
        }
    }
    ranks.broadcast(outcome);
    const std::string message = outcome.substr(1);
    switch (outcome.empty() ? k_no_error : outcome[0]) {
    case k_input_error:
        throw InputError(message);
    case k_io_error:
        throw IoError(message);
    case k_instability:
        throw InstabilityError(message);
    case k_other_error:
        throw std::runtime_error(message);
    default:
        return;
    }
}

} // namespace fibershear
