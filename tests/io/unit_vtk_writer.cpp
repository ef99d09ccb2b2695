#include "io/VtkWriter.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace fibershear;
namespace fs = std::filesystem;

namespace {

class VtkWriterTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() /
                ("fibershear_vtk_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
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

/// Three fibers of five points with distinct, non-round values everywhere.
FiberSet sample_fibers() {
    FiberSet f(3, 5);
    for (int a = 0; a < 3; ++a) {
        for (int p = 0; p < 5; ++p) {
            const std::size_t i = f.index(a, p);
            f.position.set(i, {0.1 * a + 0.25 * p + 1.0 / 3.0, 1.5 + a, -0.7 * p});
            f.velocity.set(i, {1e-3 * p, -2.0 * a, 3.25});
        }
        for (int h = 0; h < 4; ++h) {
            f.tension[static_cast<std::size_t>(a) * 4 + h] = 10.0 * a + h + 1.0;
        }
    }
    return f;
}

/// The value of attribute `name` in the first tag `tag` of `xml`.
std::string attribute(const std::string& xml, const std::string& tag, const std::string& name) {
    const std::size_t at = xml.find("<" + tag + " ");
    const std::size_t end = xml.find('>', at);
    const std::size_t key = xml.find(" " + name + "=\"", at);
    if (at == std::string::npos || key == std::string::npos || key > end) {
        return "";
    }
    const std::size_t start = key + name.size() + 3;
    return xml.substr(start, xml.find('"', start) - start);
}

/// The text of DataArray `name` inside section `section` (e.g. "PointData"), and its format.
std::pair<std::string, std::string> array_text(const std::string& xml, const std::string& section,
                                               const std::string& name) {
    const std::size_t begin = xml.find("<" + section);
    const std::size_t stop = xml.find("</" + section + ">", begin);
    const std::size_t at = xml.find("Name=\"" + name + "\"", begin);
    EXPECT_LT(at, stop) << section << "/" << name;
    const std::size_t open = xml.rfind("<DataArray", at);
    const std::size_t body = xml.find('>', at) + 1;
    const std::size_t close = xml.find("</DataArray>", body);
    const std::string head = xml.substr(open, body - open);
    const std::size_t f = head.find("format=\"") + 8;
    return {xml.substr(body, close - body), head.substr(f, head.find('"', f) - f)};
}

/// Decodes standard base64, ignoring whitespace (written here, independently of the writer).
std::vector<unsigned char> decode_base64(const std::string& text) {
    std::vector<unsigned char> out;
    unsigned buffer = 0;
    int bits = 0;
    for (const char c : text) {
        int v = -1;
        if (c >= 'A' && c <= 'Z')
            v = c - 'A';
        else if (c >= 'a' && c <= 'z')
            v = c - 'a' + 26;
        else if (c >= '0' && c <= '9')
            v = c - '0' + 52;
        else if (c == '+')
            v = 62;
        else if (c == '/')
            v = 63;
        if (v < 0) {
            continue; // whitespace or '=' padding
        }
        buffer = (buffer << 6) | static_cast<unsigned>(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<unsigned char>((buffer >> bits) & 0xFFu));
        }
    }
    return out;
}

/// The values of a DataArray, from ASCII or from VTK's uncompressed base64 with a UInt64 byte
/// count in front; the byte count must match the data.
template <class T>
std::vector<T> values_of(const std::string& xml, const std::string& section,
                         const std::string& name) {
    const auto [text, format] = array_text(xml, section, name);
    std::vector<T> values;
    if (format == "ascii") {
        std::istringstream in(text);
        T v{};
        while (in >> v) {
            values.push_back(v);
        }
        return values;
    }
    EXPECT_EQ(format, "binary");
    const std::vector<unsigned char> raw = decode_base64(text);
    std::uint64_t bytes = 0;
    EXPECT_GE(raw.size(), sizeof bytes);
    std::memcpy(&bytes, raw.data(), sizeof bytes);
    EXPECT_EQ(bytes, raw.size() - sizeof bytes) << name;
    values.resize(bytes / sizeof(T));
    std::memcpy(values.data(), raw.data() + sizeof bytes, bytes);
    return values;
}

void expect_sample_content(const std::string& xml) {
    const FiberSet f = sample_fibers();
    EXPECT_EQ(attribute(xml, "VTKFile", "type"), "PolyData");
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfPoints"), "15");
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfLines"), "3");
    const auto connectivity = values_of<std::int64_t>(xml, "Lines", "connectivity");
    const auto offsets = values_of<std::int64_t>(xml, "Lines", "offsets");
    ASSERT_EQ(connectivity.size(), 15u);
    for (std::int64_t i = 0; i < 15; ++i) {
        EXPECT_EQ(connectivity[i], i);
    }
    EXPECT_EQ(offsets, (std::vector<std::int64_t>{5, 10, 15}));
    const auto points = values_of<double>(xml, "Points", "Points");
    const auto velocity = values_of<double>(xml, "PointData", "velocity");
    ASSERT_EQ(points.size(), 45u);
    ASSERT_EQ(velocity.size(), 45u);
    for (std::size_t i = 0; i < 15; ++i) {
        // Bit-for-bit: binary is exact and ASCII uses shortest round-trip decimals.
        EXPECT_EQ(points[3 * i], f.position.x[i]);
        EXPECT_EQ(points[3 * i + 1], f.position.y[i]);
        EXPECT_EQ(points[3 * i + 2], f.position.z[i]);
        EXPECT_EQ(velocity[3 * i + 1], f.velocity.y[i]);
    }
    EXPECT_EQ(values_of<std::int32_t>(xml, "PointData", "fiber"),
              (std::vector<std::int32_t>{0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2}));
    EXPECT_EQ(values_of<std::int32_t>(xml, "CellData", "fiber"),
              (std::vector<std::int32_t>{0, 1, 2}));
    // Fiber 1 has T = 11, 12, 13, 14 on its half-points and 0 at the free ends:
    // point values 5.5, 11.5, 12.5, 13.5, 7.
    const auto tension = values_of<double>(xml, "PointData", "tension");
    ASSERT_EQ(tension.size(), 15u);
    EXPECT_EQ(tension[5], 5.5);
    EXPECT_EQ(tension[6], 11.5);
    EXPECT_EQ(tension[8], 13.5);
    EXPECT_EQ(tension[9], 7.0);
}

} // namespace

TEST(Base64, KnownVectors) {
    // RFC 4648 section 10 test vectors.
    const auto enc = [](const std::string& s) {
        return base64_encode(reinterpret_cast<const unsigned char*>(s.data()), s.size());
    };
    EXPECT_EQ(enc(""), "");
    EXPECT_EQ(enc("f"), "Zg==");
    EXPECT_EQ(enc("fo"), "Zm8=");
    EXPECT_EQ(enc("foo"), "Zm9v");
    EXPECT_EQ(enc("foob"), "Zm9vYg==");
    EXPECT_EQ(enc("fooba"), "Zm9vYmE=");
    EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
}

TEST(VtkWriter, AsciiPolylinesParseBack) {
    expect_sample_content(fibers_to_vtp(sample_fibers(), VtkEncoding::ascii));
}

TEST(VtkWriter, BinaryPolylinesParseBack) {
    expect_sample_content(fibers_to_vtp(sample_fibers(), VtkEncoding::binary));
}

TEST(VtkWriter, EmptyFiberSetIsAValidFile) {
    const std::string xml = fibers_to_vtp(FiberSet(0, 17), VtkEncoding::binary);
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfPoints"), "0");
    EXPECT_TRUE(values_of<double>(xml, "Points", "Points").empty());
}

TEST_F(VtkWriterTest, SnapshotsAndCollectionOnDisk) {
    FiberSnapshotWriter writer(m_dir / "snapshots");
    const FiberSet f = sample_fibers();
    EXPECT_EQ(writer.write(f, 0.0).filename(), "fibers_000000.vtp");
    EXPECT_EQ(writer.write(f, 0.125).filename(), "fibers_000001.vtp");
    expect_sample_content(read_text(m_dir / "snapshots" / "fibers_000001.vtp"));
    const std::string pvd = read_text(m_dir / "snapshots" / "fibers.pvd");
    EXPECT_NE(
        pvd.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"fibers_000000.vtp\"/>"),
        std::string::npos)
        << pvd;
    EXPECT_NE(pvd.find("timestep=\"0.125\""), std::string::npos) << pvd;
    for (const auto& entry : fs::directory_iterator(m_dir / "snapshots")) {
        EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
    }
    if (std::system("xmllint --version > /dev/null 2>&1") == 0) {
        for (const char* name : {"fibers_000000.vtp", "fibers.pvd"}) {
            const std::string cmd =
                "xmllint --noout '" + (m_dir / "snapshots" / name).string() + "'";
            EXPECT_EQ(std::system(cmd.c_str()), 0) << name;
        }
    }
}

TEST_F(VtkWriterTest, ReadableByVtkItself) {
    // VTK's own XML reader, through its Python bindings: Debian's python3-vtk9, which `make
    // deps` installs for /usr/bin/python3 (the python3 first on a PATH may be another build
    // without them). Missing bindings fail the test: a skipped check proves nothing.
    const std::string python = "/usr/bin/python3";
    const std::string imports = "from vtkmodules.vtkIOXML import vtkXMLPolyDataReader\n"
                                "from vtkmodules.vtkCommonCore import vtkIdList\n";
    fs::create_directories(m_dir);
    const fs::path probe = m_dir / "probe.py";
    std::ofstream(probe) << imports;
    ASSERT_EQ(std::system((python + " '" + probe.string() + "' > /dev/null 2>&1").c_str()), 0)
        << python << " cannot import VTK: install python3-vtk9 (make deps)";
    const fs::path script = m_dir / "read.py";
    std::ofstream(script)
        << "import sys\n"
        << imports
        << "ok = True\n"
           "for name in sys.argv[1:]:\n"
           "    r = vtkXMLPolyDataReader()\n"
           "    r.SetFileName(name)\n"
           "    r.Update()\n"
           "    d = r.GetOutput()\n"
           "    ok = ok and d.GetNumberOfPoints() == 15 and d.GetNumberOfLines() == 3\n"
           "    ok = ok and d.GetPoint(7)[0] == 0.1 + 0.5 + 1.0 / 3.0\n"
           "    ok = ok and d.GetPoint(7)[2] == -0.7 * 2\n"
           "    ids = vtkIdList()\n"
           "    d.GetCellPoints(1, ids)\n"
           "    ok = ok and [ids.GetId(i) for i in range(ids.GetNumberOfIds())]"
           " == [5, 6, 7, 8, 9]\n"
           "    pd = d.GetPointData()\n"
           "    ok = ok and pd.GetArray('tension').GetValue(6) == 11.5\n"
           "    ok = ok and pd.GetArray('fiber').GetValue(10) == 2\n"
           "    ok = ok and pd.GetArray('velocity').GetTuple3(4)[0] == 4e-3\n"
           "sys.exit(0 if ok else 1)\n";
    std::string cmd = python + " '" + script.string() + "'";
    for (const VtkEncoding encoding : {VtkEncoding::binary, VtkEncoding::ascii}) {
        FiberSnapshotWriter writer(m_dir / (encoding == VtkEncoding::ascii ? "a" : "b"), encoding);
        cmd += " '";
        cmd += writer.write(sample_fibers(), 0.5).string();
        cmd += "'";
    }
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}
