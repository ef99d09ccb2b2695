#include "io/FlowSnapshot.hpp"

#include "io/Hdf5File.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

class FlowSnapshotTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() /
                ("fibershear_flow_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
        fs::remove_all(m_dir);
    }
    void TearDown() override { fs::remove_all(m_dir); }
    fs::path m_dir;
};

std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::size_t count_of(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
        ++n;
    }
    return n;
}

/// A grid of 6 x 4 x 5 cells, dx = 0.25, and fields with known values at their own points:
/// u = i + 10 j + 100 k (face indices), v = y^2 at the v-faces, w = sin(2 pi z / Lz), p = x y z.
struct Flow {
    StaggeredGrid grid{6, 4, 5, 0.25};
    FaceXField u{grid};
    FaceYField v{grid};
    FaceZField w{grid};
    CenterField p{grid};

    Flow() {
        for (int k = 0; k < grid.nz(); ++k) {
            for (int i = 0; i < grid.nx(); ++i) {
                for (int j = 0; j < grid.ny(); ++j) {
                    u(i, j, k) = i + 10.0 * j + 100.0 * k;
                    const double z = grid.coordinate(Location::FaceZ, 2, k);
                    w(i, j, k) = std::sin(2.0 * std::numbers::pi * z / grid.lz());
                    p(i, j, k) = grid.coordinate(Location::Center, 0, i) *
                                 grid.coordinate(Location::Center, 1, j) *
                                 grid.coordinate(Location::Center, 2, k);
                }
                for (int j = 0; j <= grid.ny(); ++j) {
                    const double y = grid.coordinate(Location::FaceY, 1, j);
                    v(i, j, k) = y * y;
                }
            }
        }
        // Garbage in the ghost layers: the interpolation must not read them.
        u(-1, 0, 0) = u(6, 0, 0) = w(0, 0, -1) = w(0, 0, 5) = 1e30;
    }
};

} // namespace

TEST(FlowSnapshot, CentreInterpolationIsTheFaceMeanWithPeriodicWrap) {
    Flow f;
    const std::size_t n = 6 * 4 * 5;
    std::vector<double> uc(n), vc(n), wc(n);
    velocity_at_centers(f.u, f.v, f.w, uc, vc, wc);
    const double dx = 0.25;
    for (int k = 0; k < 5; ++k) {
        for (int j = 0; j < 4; ++j) {
            for (int i = 0; i < 6; ++i) {
                const std::size_t c = (static_cast<std::size_t>(k) * 4 + j) * 6 + i;
                // u: the mean of faces i and i+1, face 6 being face 0 (periodic).
                const double u_right = (i == 5) ? 0.0 : i + 1.0;
                EXPECT_DOUBLE_EQ(uc[c], 0.5 * (i + u_right) + 10.0 * j + 100.0 * k);
                // v = y^2: the face mean is y_c^2 + (dx/2)^2 exactly.
                const double yc = (j + 0.5) * dx;
                EXPECT_NEAR(vc[c], yc * yc + 0.25 * dx * dx, 1e-15);
                // w = sin(kz z): the face mean is sin(kz z_c) cos(kz dx/2) exactly (second
                // order: the error is bounded by 1 - cos(kz dx / 2)).
                const double kz = 2.0 * std::numbers::pi / 1.25;
                EXPECT_NEAR(wc[c], std::sin(kz * (k + 0.5) * dx) * std::cos(0.5 * kz * dx), 1e-15);
            }
        }
    }
}

TEST_F(FlowSnapshotTest, DatasetsReadBackWithTheHdf5Api) {
    Flow f;
    FlowSnapshotWriter writer(m_dir / "snapshots", f.grid);
    const fs::path h5 = writer.write(f.u, f.v, f.w, f.p, 0.5);
    EXPECT_EQ(h5, m_dir / "snapshots" / "flow_000000.h5");

    // Read /u and /p with the plain HDF5 C API, independent of Hdf5File.
    const hid_t file = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    for (const char* name : {"u", "p"}) {
        const hid_t set = H5Dopen2(file, name, H5P_DEFAULT);
        ASSERT_GE(set, 0) << name;
        const hid_t space = H5Dget_space(set);
        hsize_t dims[3] = {0, 0, 0};
        ASSERT_EQ(H5Sget_simple_extent_ndims(space), 3);
        H5Sget_simple_extent_dims(space, dims, nullptr);
        EXPECT_EQ(dims[0], 5u);
        EXPECT_EQ(dims[1], 4u);
        EXPECT_EQ(dims[2], 6u);
        std::vector<double> data(120);
        ASSERT_GE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
        // Cell (i, j, k) = (2, 3, 4) is entry (4 * 4 + 3) * 6 + 2 (x fastest).
        const double expected =
            std::string(name) == "u" ? 2.5 + 30.0 + 400.0 : 0.625 * 0.875 * 1.125;
        EXPECT_DOUBLE_EQ(data[(4 * 4 + 3) * 6 + 2], expected) << name;
        H5Sclose(space);
        H5Dclose(set);
    }
    H5Fclose(file);

    const Hdf5File back = Hdf5File::open_read(h5);
    EXPECT_EQ(back.read_double_attribute("/", "strain"), 0.5);
    EXPECT_EQ(back.read_int_attribute("/", "index"), 0);
    const std::vector<double> v = back.read_double("v");
    const std::vector<double> w = back.read_double("w");
    ASSERT_EQ(v.size(), 120u);
    EXPECT_NEAR(v[0], 0.125 * 0.125 + 0.25 * 0.0625, 1e-15);
    EXPECT_NEAR(w[0],
                std::sin(2.0 * std::numbers::pi * 0.125 / 1.25) *
                    std::cos(std::numbers::pi * 0.25 / 1.25),
                1e-15);
}

TEST_F(FlowSnapshotTest, XdmfFilesAreWellFormedWithTheRightDimensions) {
    Flow f;
    FlowSnapshotWriter writer(m_dir, f.grid);
    writer.write(f.u, f.v, f.w, f.p, 0.0);
    writer.write(f.u, f.v, f.w, f.p, 0.25);
    ASSERT_EQ(writer.entries().size(), 2u);
    EXPECT_EQ(writer.entries()[1].index, 1);

    const std::string one = read_text(m_dir / "flow_000001.xmf");
    EXPECT_NE(one.find("TopologyType=\"3DCoRectMesh\" Dimensions=\"5 4 6\""), std::string::npos)
        << one;
    // Origin at the first cell centre (dx/2 in every direction), spacing dx.
    EXPECT_NE(one.find(">0.125 0.125 0.125</DataItem>"), std::string::npos) << one;
    EXPECT_NE(one.find(">0.25 0.25 0.25</DataItem>"), std::string::npos) << one;
    EXPECT_NE(one.find("<Time Value=\"0.25\"/>"), std::string::npos) << one;
    EXPECT_NE(one.find("flow_000001.h5:/p"), std::string::npos) << one;
    EXPECT_EQ(count_of(one, "<Attribute "), 5u);
    EXPECT_NE(one.find("Dimensions=\"5 4 6 3\""), std::string::npos) << one;

    const std::string all = read_text(m_dir / "flow.xmf");
    EXPECT_NE(all.find("CollectionType=\"Temporal\""), std::string::npos);
    EXPECT_EQ(count_of(all, "<Time Value="), 2u);
    EXPECT_NE(all.find("flow_000000.h5:/u"), std::string::npos);
    EXPECT_NE(all.find("flow_000001.h5:/u"), std::string::npos);

    for (const auto& entry : fs::directory_iterator(m_dir)) {
        EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
    }
}

TEST_F(FlowSnapshotTest, ReadableByH5pyThroughTheXdmfReferences) {
    // What ParaView does with flow.xmf: parse the XML, follow each DataItem's "file.h5:/set"
    // reference and read the dataset; here with Python's XML parser and h5py (Debian's
    // python3-h5py, which `make deps` installs for /usr/bin/python3). Missing h5py fails the
    // test: a skipped check proves nothing.
    const std::string python = "/usr/bin/python3";
    Flow f;
    FlowSnapshotWriter writer(m_dir, f.grid);
    writer.write(f.u, f.v, f.w, f.p, 0.0);
    writer.write(f.u, f.v, f.w, f.p, 0.25);
    const fs::path script = m_dir / "read.py";
    std::ofstream(script)
        << "import os, sys\n"
           "import xml.etree.ElementTree as ET\n"
           "import h5py\n"
           "xmf = sys.argv[1]\n"
           "for single in sys.argv[2:]:\n"
           "    ET.parse(single)  # each step's own file is well-formed XML too\n"
           "grids = [g for g in ET.parse(xmf).getroot().iter('Grid')\n"
           "         if g.get('GridType') == 'Uniform']\n"
           "assert len(grids) == 2, len(grids)\n"
           "for n, grid in enumerate(grids):\n"
           "    assert float(grid.find('Time').get('Value')) == 0.25 * n\n"
           "    dims = [int(x) for x in grid.find('Topology').get('Dimensions').split()]\n"
           "    assert dims == [5, 4, 6], dims\n"
           "    values = {}\n"
           "    for attr in grid.findall('Attribute'):\n"
           "        for item in attr.iter('DataItem'):\n"
           "            if item.get('Format') != 'HDF':\n"
           "                continue\n"
           "            name, path = item.text.strip().split(':')\n"
           "            with h5py.File(os.path.join(os.path.dirname(xmf), name), 'r') as h5:\n"
           "                data = h5[path][()]\n"
           "            assert list(data.shape) == dims, (path, data.shape)\n"
           "            assert [int(x) for x in item.get('Dimensions').split()] == dims\n"
           "            values[attr.get('Name') + path] = data\n"
           "    assert sorted(values) == ['p/p', 'u/u', 'v/v', 'velocity/u', 'velocity/v',\n"
           "                              'velocity/w', 'w/w'], sorted(values)\n"
           "    # Cell (i, j, k) = (2, 3, 4), stored [k][j][i]: the values of Flow at the centre.\n"
           "    assert values['u/u'][4][3][2] == 2.5 + 30.0 + 400.0\n"
           "    assert values['p/p'][4][3][2] == 0.625 * 0.875 * 1.125\n"
           "    assert (values['velocity/v'] == values['v/v']).all()\n";
    std::string cmd = python + " '" + script.string() + "'";
    for (const char* name : {"flow.xmf", "flow_000000.xmf", "flow_000001.xmf"}) {
        cmd += " '" + (m_dir / name).string() + "'";
    }
    EXPECT_EQ(std::system(cmd.c_str()), 0)
        << cmd << " (needs h5py for " << python << ": install python3-h5py, make deps)";
}

TEST_F(FlowSnapshotTest, ContinuesNumberingFromGivenEntries) {
    Flow f;
    FlowSnapshotWriter writer(m_dir, f.grid, {SnapshotEntry{0, 0.0}, SnapshotEntry{1, 0.5}});
    EXPECT_EQ(writer.write(f.u, f.v, f.w, f.p, 1.0).filename(), "flow_000002.h5");
    EXPECT_EQ(count_of(read_text(m_dir / "flow.xmf"), "<Time Value="), 3u);
}
