// Output writers: H5MD layout and values read back with the HDF5 C API,
// XDMF, LAMMPS dump and thermo log contents, and failure behaviour.
#include "io/frame.hpp"
#include "io/h5md_writer.hpp"
#include "io/lammps_dump.hpp"
#include "io/thermo_log.hpp"
#include "io/xdmf_writer.hpp"
#include "h5_read.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace cntdem::io;
using cntdem::testing::dims;
using cntdem::testing::Id;
using cntdem::testing::read;

namespace {

constexpr std::size_t kN = 5;
constexpr double kPi = 3.14159265358979323846;

std::string string_attr(hid_t file, const char* obj, const char* name) {
  Id a{H5Aopen_by_name(file, obj, name, H5P_DEFAULT, H5P_DEFAULT)};
  if (a < 0) return "<missing>";
  Id t{H5Aget_type(a)};
  std::string s(H5Tget_size(t), '\0');
  H5Aread(a, t, s.data());
  return s.c_str();
}

std::vector<int> int_attr(hid_t file, const char* obj, const char* name) {
  Id a{H5Aopen_by_name(file, obj, name, H5P_DEFAULT, H5P_DEFAULT)};
  Id s{H5Aget_space(a)};
  std::vector<int> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  H5Aread(a, H5T_NATIVE_INT, out.data());
  return out;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t k = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++k;
  return k;
}

StaticData make_static() {
  StaticData d;
  d.n = kN;
  for (std::size_t i = 0; i < kN; ++i) {
    d.id.push_back(static_cast<long>(i));
    d.tube.push_back(i < 3 ? 0 : 1);
    d.radius.push_back(10.0 + static_cast<double>(i));
    d.tube_radius.push_back(6.8);
  }
  d.bonds = {{0, 1}, {1, 2}};
  d.box_lo = {-1, -2, -3};
  d.box_hi = {4, 5, 6};
  d.scene_text = "[scene]\nname = \"unit test\"\n";
  d.scene_name = "unit test";
  d.program_version = "0.1.0";
  d.git_hash = "abc123";
  return d;
}

// Deterministic frame `f`: element i turned by i*45 degrees about z, so its
// axis is (cos, sin, 0) of that angle.
struct FrameData {
  std::vector<double> x, v, q, w, F;
  Frame frame;
  explicit FrameData(int f) {
    for (std::size_t i = 0; i < kN; ++i) {
      const double a = static_cast<double>(i) * kPi / 4;
      for (int k = 0; k < 3; ++k) {
        x.push_back(100.0 * f + 10.0 * static_cast<double>(i) + k);
        v.push_back(f + 0.5 * k);
        w.push_back(-f - 0.25 * k);
        F.push_back(1e-3 * (f + k));
      }
      for (double c : {std::cos(a / 2), 0.0, 0.0, std::sin(a / 2)}) q.push_back(c);
    }
    frame.step = 10L * f;
    frame.time = 0.01 * f;
    frame.position = x.data();
    frame.velocity = v.data();
    frame.orientation = q.data();
    frame.angular_velocity = w.data();
    frame.force = F.data();
  }
};

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "cntdem_io_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir = tmpl;
  }
  void TearDown() override { fs::remove_all(dir); }

  // Writes 3 frames and 3 observables samples with every writer.
  void write_run() {
    const StaticData d = make_static();
    H5mdWriter h5(h5_path().string(), d);
    XdmfWriter xdmf((dir / "run.xdmf").string(), "run.h5", d.n);
    LammpsDump dump((dir / "run.dump").string(), d);
    ThermoLog log((dir / "thermo.log").string(), {"time[ps]", "E_total[eV]"});
    for (int f = 0; f < 3; ++f) {
      FrameData fd(f);
      h5.write_frame(fd.frame);
      xdmf.add_frame(fd.frame.step, fd.frame.time);
      dump.write_frame(fd.frame);
      h5.write_observables(fd.frame.step, fd.frame.time, {{"E_bond", 1.0 + f}, {"E_total", -2.0 * f}}, {"eV", "eV"});
      log.write(fd.frame.step, {fd.frame.time, -2.0 * f});
    }
    xdmf.flush();  // as a run does at its end
    EXPECT_EQ(h5.frames(), 3u);
    EXPECT_EQ(xdmf.frames(), 3u);
  }

  fs::path h5_path() const { return dir / "run.h5"; }

  fs::path dir;
};

TEST_F(IoTest, H5mdLayoutAndValues) {
  write_run();
  Id file{H5Fopen(h5_path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)};
  ASSERT_GE(file, 0);

  EXPECT_EQ(int_attr(file, "/h5md", "version"), (std::vector<int>{1, 1}));
  EXPECT_EQ(string_attr(file, "/h5md/creator", "name"), "cntdem");
  EXPECT_EQ(string_attr(file, "/h5md/creator", "version"), "0.1.0");
  EXPECT_NE(string_attr(file, "/h5md/author", "name"), "<missing>");
  EXPECT_EQ(int_attr(file, "/particles/tubes/box", "dimension"), (std::vector<int>{3}));
  EXPECT_EQ(read<double>(file, "/particles/tubes/box/edges", H5T_NATIVE_DOUBLE), (std::vector<double>{5, 7, 9}));
  {
    Id a{H5Aopen_by_name(file, "/particles/tubes/box", "boundary", H5P_DEFAULT, H5P_DEFAULT)};
    Id t{H5Aget_type(a)};
    const std::size_t w = H5Tget_size(t);
    std::vector<char> buf(3 * w);
    ASSERT_GE(H5Aread(a, t, buf.data()), 0);
    for (int k = 0; k < 3; ++k) EXPECT_STREQ(&buf[k * w], "none");
  }

  const std::pair<const char*, hsize_t> elements[] = {{"position", 3},         {"velocity", 3}, {"orientation", 4},
                                                      {"angular_velocity", 3}, {"force", 3},    {"axis", 3}};
  for (const auto& [name, dim] : elements) {
    const std::string g = std::string("/particles/tubes/") + name;
    EXPECT_EQ(dims(file, (g + "/value").c_str()), (std::vector<hsize_t>{3, kN, dim})) << name;
    EXPECT_EQ(read<long>(file, (g + "/step").c_str(), H5T_NATIVE_LONG), (std::vector<long>{0, 10, 20})) << name;
    EXPECT_EQ(read<double>(file, (g + "/time").c_str(), H5T_NATIVE_DOUBLE), (std::vector<double>{0.0, 0.01, 0.02}))
        << name;
    EXPECT_EQ(string_attr(file, (g + "/time").c_str(), "unit"), "ps");
  }
  EXPECT_EQ(string_attr(file, "/particles/tubes/position/value", "unit"), "Angstrom");
  EXPECT_EQ(string_attr(file, "/particles/tubes/velocity/value", "unit"), "Angstrom ps-1");
  EXPECT_EQ(string_attr(file, "/particles/tubes/angular_velocity/value", "unit"), "rad ps-1");
  EXPECT_EQ(string_attr(file, "/particles/tubes/force/value", "unit"), "eV Angstrom-1");
  EXPECT_EQ(string_attr(file, "/particles/tubes/orientation/value", "unit"), "<missing>");
  EXPECT_NE(string_attr(file, "/particles/tubes/orientation/value", "convention").find("(w,x,y,z)"), std::string::npos);

  const auto x = read<double>(file, "/particles/tubes/position/value", H5T_NATIVE_DOUBLE);
  const FrameData last(2);
  EXPECT_EQ(std::vector<double>(x.begin() + 2 * 3 * kN, x.end()), last.x);
  const auto q = read<double>(file, "/particles/tubes/orientation/value", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(std::vector<double>(q.begin() + 2 * 4 * kN, q.end()), last.q);
  const auto axis = read<double>(file, "/particles/tubes/axis/value", H5T_NATIVE_DOUBLE);
  for (std::size_t i = 0; i < kN; ++i) {
    const double a = static_cast<double>(i) * kPi / 4;
    EXPECT_NEAR(axis[3 * i + 0], std::cos(a), 1e-12) << i;
    EXPECT_NEAR(axis[3 * i + 1], std::sin(a), 1e-12) << i;
    EXPECT_NEAR(axis[3 * i + 2], 0.0, 1e-12) << i;
  }

  EXPECT_EQ(read<long>(file, "/particles/tubes/id", H5T_NATIVE_LONG), (std::vector<long>{0, 1, 2, 3, 4}));
  EXPECT_EQ(read<int>(file, "/particles/tubes/species", H5T_NATIVE_INT), (std::vector<int>{0, 0, 0, 1, 1}));
  EXPECT_EQ(read<double>(file, "/particles/tubes/radius", H5T_NATIVE_DOUBLE),
            (std::vector<double>{10, 11, 12, 13, 14}));
  EXPECT_EQ(string_attr(file, "/particles/tubes/radius", "unit"), "Angstrom");
  EXPECT_EQ(string_attr(file, "/particles/tubes/tube_radius", "unit"), "Angstrom");

  EXPECT_EQ(dims(file, "/connectivity/bonds"), (std::vector<hsize_t>{2, 2}));
  EXPECT_EQ(read<long>(file, "/connectivity/bonds", H5T_NATIVE_LONG), (std::vector<long>{0, 1, 1, 2}));
  {
    Id a{H5Aopen_by_name(file, "/connectivity/bonds", "particles_group", H5P_DEFAULT, H5P_DEFAULT)};
    hobj_ref_t ref;
    ASSERT_GE(H5Aread(a, H5T_STD_REF_OBJ, &ref), 0);
    Id target{H5Rdereference2(file, H5P_DEFAULT, H5R_OBJECT, &ref)};
    char name[64] = {};
    H5Iget_name(target, name, sizeof name);
    EXPECT_STREQ(name, "/particles/tubes");
  }

  EXPECT_EQ(read<double>(file, "/observables/E_bond/value", H5T_NATIVE_DOUBLE), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(read<double>(file, "/observables/E_total/time", H5T_NATIVE_DOUBLE), (std::vector<double>{0.0, 0.01, 0.02}));
  EXPECT_EQ(read<long>(file, "/observables/E_total/step", H5T_NATIVE_LONG), (std::vector<long>{0, 10, 20}));
  EXPECT_EQ(string_attr(file, "/observables/E_total/value", "unit"), "eV");

  {
    Id d{H5Dopen2(file, "/parameters/scene", H5P_DEFAULT)};
    Id t{H5Dget_type(d)};
    std::string s(H5Tget_size(t), '\0');
    ASSERT_GE(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data()), 0);
    EXPECT_STREQ(s.c_str(), make_static().scene_text.c_str());
  }
  EXPECT_EQ(string_attr(file, "/parameters/scene", "scene_name"), "unit test");
  EXPECT_EQ(string_attr(file, "/parameters/scene", "git_hash"), "abc123");
}

// With bonds that can break, /connectivity/bonds is H5MD time-dependent: one
// row per bond and frame, (-1, -1) for a broken bond, the particles' step and time.
TEST_F(IoTest, H5mdConnectivityFollowsBrokenBonds) {
  StaticData d = make_static();
  d.bonds_change = true;
  {
    H5mdWriter h5(h5_path().string(), d);
    const int intact[3][2] = {{1, 1}, {1, 0}, {1, 0}};
    for (int f = 0; f < 3; ++f) {
      FrameData fd(f);
      fd.frame.bond_intact = intact[f];
      h5.write_frame(fd.frame);
    }
    FrameData fd(3);
    EXPECT_THROW(h5.write_frame(fd.frame), std::invalid_argument);  // no flags: refused, not guessed
  }
  Id file{H5Fopen(h5_path().string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)};
  ASSERT_GE(file, 0);
  EXPECT_EQ(dims(file, "/connectivity/bonds/value"), (std::vector<hsize_t>{3, 2, 2}));
  EXPECT_EQ(read<long>(file, "/connectivity/bonds/value", H5T_NATIVE_LONG),
            (std::vector<long>{0, 1, 1, 2, 0, 1, -1, -1, 0, 1, -1, -1}));
  EXPECT_EQ(read<long>(file, "/connectivity/bonds/step", H5T_NATIVE_LONG),
            read<long>(file, "/particles/tubes/position/step", H5T_NATIVE_LONG));
  Id a{H5Aopen_by_name(file, "/connectivity/bonds/value", "fill_value", H5P_DEFAULT, H5P_DEFAULT)};
  long fill = 0;
  ASSERT_GE(H5Aread(a, H5T_NATIVE_LONG, &fill), 0);
  EXPECT_EQ(fill, -1);
}

TEST_F(IoTest, XdmfNamesH5FileAndFrames) {
  write_run();
  const std::string xml = slurp(dir / "run.xdmf");
  EXPECT_FALSE(fs::exists(dir / "run.xdmf.tmp"));
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_EQ(count(xml, "<Time Value="), 3u);
  EXPECT_NE(xml.find("<Time Value=\"0.02\"/>"), std::string::npos);
  EXPECT_NE(xml.find("run.h5:/particles/tubes/position/value"), std::string::npos);
  EXPECT_NE(xml.find(">2 0 0 1 1 1 1 5 3<"), std::string::npos);  // last frame's hyperslab
  // Every hyperslab names the dataset's current shape, in every frame.
  EXPECT_EQ(count(xml, "Dimensions=\"3 5 3\""), 9u);
  EXPECT_EQ(xml.find('\x01'), std::string::npos);
  for (const char* a : {"radius", "tube_radius", "tube", "id", "velocity", "axis"})
    EXPECT_NE(xml.find(std::string("<Attribute Name=\"") + a + "\""), std::string::npos) << a;
  EXPECT_EQ(xml.rfind("</Xdmf>\n"), xml.size() - 8);
}

// The sidecar is rewritten only when its frame count doubles, so a run of F
// frames costs O(F) in all (it was rewritten whole at every frame: 4000
// frames took 51 s); between rewrites it lists at least half the frames and
// is always a whole, valid file; flush() brings it up to date.
TEST_F(IoTest, XdmfRewritesAreAmortisedConstantPerFrame) {
  XdmfWriter xdmf((dir / "long.xdmf").string(), "long.h5", kN);
  const std::size_t frames = 4000;
  for (std::size_t k = 0; k < frames; ++k) {
    xdmf.add_frame(static_cast<long>(k), 0.01 * k);
    ASSERT_GE(2 * xdmf.frames_on_disk(), xdmf.frames()) << k;
  }
  EXPECT_LE(xdmf.rewrites(), 13u);  // frames 1, 2, 4, ..., 2048: log2(4000) + 1
  std::string xml = slurp(dir / "long.xdmf");
  EXPECT_EQ(count(xml, "<Time Value="), xdmf.frames_on_disk());
  EXPECT_EQ(xml.rfind("</Xdmf>\n"), xml.size() - 8);
  xdmf.flush();
  xml = slurp(dir / "long.xdmf");
  EXPECT_EQ(count(xml, "<Time Value="), frames);
  EXPECT_NE(xml.find("Dimensions=\"4000 5 3\""), std::string::npos);
  EXPECT_EQ(xml.find("Dimensions=\"2048 5 3\""), std::string::npos);  // every frame names the final shape
}

TEST_F(IoTest, XdmfIsValidBeforeTheFirstFrame) {
  XdmfWriter xdmf((dir / "empty.xdmf").string(), "empty.h5", kN);
  const std::string xml = slurp(dir / "empty.xdmf");
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_EQ(count(xml, "<Grid"), 1u);
  EXPECT_EQ(xml.rfind("</Xdmf>\n"), xml.size() - 8);
}

TEST_F(IoTest, LammpsDumpFrames) {
  write_run();
  std::ifstream in(dir / "run.dump");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  const std::size_t per_frame = 9 + kN;
  ASSERT_EQ(lines.size(), 3 * per_frame);
  EXPECT_EQ(count(slurp(dir / "run.dump"), "ITEM: TIMESTEP"), 3u);
  const std::size_t f2 = 2 * per_frame;
  EXPECT_EQ(lines[f2 + 0], "ITEM: TIMESTEP");
  EXPECT_EQ(lines[f2 + 1], "20");
  EXPECT_EQ(lines[f2 + 2], "ITEM: NUMBER OF ATOMS");
  EXPECT_EQ(lines[f2 + 3], "5");
  // open axes: the frame's bounding box, centres -/+ R (x = 200 + 10i + k, R = 10 + i)
  EXPECT_EQ(lines[f2 + 4], "ITEM: BOX BOUNDS ss ss ss");
  EXPECT_EQ(lines[f2 + 5], "190 254");
  EXPECT_EQ(lines[f2 + 6], "191 255");
  EXPECT_EQ(lines[f2 + 7], "192 256");
  EXPECT_EQ(lines[f2 + 8], "ITEM: ATOMS id type mol x y z vx vy vz quatw quati quatj quatk radius");
  // ids from 1 (LAMMPS refuses 0): element i has id i + 1
  for (std::size_t i = 0; i < kN; ++i)
    EXPECT_EQ(lines[f2 + 9 + i].substr(0, lines[f2 + 9 + i].find(' ')), std::to_string(i + 1));
  // Element 4 (tube 1): x = 200 + 40 + k, v = 2 + 0.5k, q for 180 degrees about z.
  std::istringstream atom(lines[f2 + 9 + 4]);
  std::vector<double> c;
  for (double v; atom >> v;) c.push_back(v);
  ASSERT_EQ(c.size(), 14u);
  EXPECT_EQ(c[0], 5);
  EXPECT_EQ(c[1], 2);
  EXPECT_EQ(c[2], 2);
  EXPECT_EQ(c[3], 240);
  EXPECT_EQ(c[5], 242);
  EXPECT_EQ(c[8], 3);
  EXPECT_NEAR(c[9], 0.0, 1e-9);
  EXPECT_NEAR(c[12], 1.0, 1e-9);
  EXPECT_EQ(c[13], 14);
}

TEST_F(IoTest, ThermoLogFixedColumns) {
  write_run();
  std::ifstream in(dir / "thermo.log");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].front(), '#');
  EXPECT_NE(lines[0].find("step"), std::string::npos);
  EXPECT_NE(lines[0].find("E_total[eV]"), std::string::npos);
  for (const auto& l : lines) EXPECT_EQ(l.size(), lines[0].size()) << l;
  std::istringstream row(lines[3]);
  long step;
  double t, e;
  row >> step >> t >> e;
  EXPECT_EQ(step, 20);
  EXPECT_DOUBLE_EQ(t, 0.02);
  EXPECT_DOUBLE_EQ(e, -4.0);
}

TEST_F(IoTest, WritersThrowForUnwritablePath) {
  const StaticData d = make_static();
  const std::string bad = (dir / "no_such_dir" / "run").string();
  try {
    H5mdWriter w(bad + ".h5", d);
    FAIL() << "H5mdWriter did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ".h5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(XdmfWriter(bad + ".xdmf", "run.h5", d.n), std::runtime_error);
  EXPECT_THROW(LammpsDump(bad + ".dump", d), std::runtime_error);
  EXPECT_THROW(ThermoLog(bad + ".log", {"E[eV]"}), std::runtime_error);
}

TEST_F(IoTest, BadInputThrows) {
  StaticData d = make_static();
  d.radius.pop_back();
  EXPECT_THROW(H5mdWriter((dir / "a.h5").string(), d), std::invalid_argument);

  H5mdWriter w((dir / "b.h5").string(), make_static());
  FrameData fd(0);
  fd.frame.force = nullptr;
  EXPECT_THROW(w.write_frame(fd.frame), std::invalid_argument);
  EXPECT_THROW(w.write_observables(0, 0, {{"a", 1}, {"b", 2}}, {"eV"}), std::invalid_argument);
  EXPECT_THROW(w.write_observables(0, 0, {{"ok", 1}, {"a/b", 1}}, {}), std::invalid_argument);
  w.close();
  EXPECT_THROW(w.write_frame(FrameData(0).frame), std::logic_error);
  Id file{H5Fopen((dir / "b.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)};
  EXPECT_EQ(dims(file, "/particles/tubes/position/value"), (std::vector<hsize_t>{0, kN, 3}));
  EXPECT_LE(H5Lexists(file, "/observables", H5P_DEFAULT), 0);  // nothing half written
  EXPECT_THROW(ThermoLog((dir / "t.log").string(), {"E [eV]"}), std::invalid_argument);
}

// A run killed midway: the bytes on disk after the last flush, while the
// writer is still open, must already form a readable file.
TEST_F(IoTest, UnclosedFileIsReadable) {
  H5mdWriter w(h5_path().string(), make_static());
  for (int f = 0; f < 2; ++f) {
    w.write_frame(FrameData(f).frame);
    w.write_observables(10L * f, 0.01 * f, {{"E_total", 1.5 * f}}, {"eV"});
  }
  const fs::path copy = dir / "killed.h5";
  fs::copy_file(h5_path(), copy);

  Id file{H5Fopen(copy.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)};
  ASSERT_GE(file, 0);
  EXPECT_EQ(dims(file, "/particles/tubes/position/value"), (std::vector<hsize_t>{2, kN, 3}));
  EXPECT_EQ(read<long>(file, "/particles/tubes/axis/step", H5T_NATIVE_LONG), (std::vector<long>{0, 10}));
  const auto x = read<double>(file, "/particles/tubes/position/value", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(std::vector<double>(x.begin() + 3 * kN, x.end()), FrameData(1).x);
  EXPECT_EQ(read<double>(file, "/observables/E_total/value", H5T_NATIVE_DOUBLE), (std::vector<double>{0.0, 1.5}));
}

}  // namespace

TEST_F(IoTest, PeriodicBoxBoundaryInH5mdAndDump) {
  // H5MD 1.1: box/boundary is "periodic" or "none" per axis, edges = hi - lo;
  // the LAMMPS dump header carries pp (periodic, the box) or ss (open: the
  // frame's bounding box, here z = 10i + 2 -/+ (10 + i)) per axis
  StaticData d = make_static();
  d.periodic = {true, true, false};
  {
    H5mdWriter h5(h5_path().string(), d);
    LammpsDump dump((dir / "run.dump").string(), d);
    FrameData fd(0);
    h5.write_frame(fd.frame);
    dump.write_frame(fd.frame);
  }
  Id file{H5Fopen(h5_path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)};
  ASSERT_GE(file, 0);
  Id a{H5Aopen_by_name(file, "/particles/tubes/box", "boundary", H5P_DEFAULT, H5P_DEFAULT)};
  Id t{H5Aget_type(a)};
  const std::size_t w = H5Tget_size(t);
  std::vector<char> buf(3 * w);
  ASSERT_GE(H5Aread(a, t, buf.data()), 0);
  EXPECT_STREQ(&buf[0], "periodic");
  EXPECT_STREQ(&buf[w], "periodic");
  EXPECT_STREQ(&buf[2 * w], "none");
  EXPECT_EQ(read<double>(file, "/particles/tubes/box/edges", H5T_NATIVE_DOUBLE), (std::vector<double>{5, 7, 9}));
  const std::string dump = slurp(dir / "run.dump");
  EXPECT_NE(dump.find("ITEM: BOX BOUNDS pp pp ss\n-1 4\n-2 5\n-8 56\n"), std::string::npos) << dump.substr(0, 200);
}

// Every frame's box: along open axes it encloses every element (centre -/+ R)
// and touches the outermost one; along periodic axes it is the periodic box.
// Positions spread over +-1e4 A with a drift, so the box moves between frames.
TEST_F(IoTest, LammpsDumpFrameBoxEnclosesEveryAtom) {
  StaticData d = make_static();
  d.periodic = {true, false, false};
  const int frames = 4;
  {
    LammpsDump dump((dir / "run.dump").string(), d);
    for (int f = 0; f < frames; ++f) {
      FrameData fd(f);
      for (std::size_t i = 0; i < kN; ++i)
        for (int k = 0; k < 3; ++k)
          fd.x[3 * i + k] =
              1e4 * std::sin(1.3 * static_cast<double>(3 * i + k) + 0.7 * f) + 123.456789 * f * (k - 1) + 0.1;
      dump.write_frame(fd.frame);
    }
  }
  std::ifstream in(dir / "run.dump");
  for (int f = 0; f < frames; ++f) {
    std::string l;
    for (int k = 0; k < 4; ++k) std::getline(in, l);
    std::getline(in, l);
    ASSERT_EQ(l, "ITEM: BOX BOUNDS pp ss ss");
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) in >> lo[k] >> hi[k];
    std::getline(in, l);
    std::getline(in, l);
    ASSERT_EQ(l.rfind("ITEM: ATOMS id", 0), 0u) << l;
    EXPECT_EQ(lo[0], d.box_lo[0]);
    EXPECT_EQ(hi[0], d.box_hi[0]);
    double a[3] = {1e300, 1e300, 1e300}, b[3] = {-1e300, -1e300, -1e300};
    for (std::size_t i = 0; i < kN; ++i) {
      std::getline(in, l);
      std::istringstream atom(l);
      std::vector<double> c;
      for (double v; atom >> v;) c.push_back(v);
      ASSERT_EQ(c.size(), 14u);
      EXPECT_EQ(c[0], static_cast<double>(i + 1));
      const double r = c[13];
      for (int k = 1; k < 3; ++k) {
        // the exact centre lies R inside (the bounds carry 17 digits), the
        // written one (10 digits) to its rounding
        const double x =
            1e4 * std::sin(1.3 * static_cast<double>(3 * i + k) + 0.7 * f) + 123.456789 * f * (k - 1) + 0.1;
        EXPECT_LE(lo[k], x - r) << "frame " << f << " element " << i << " axis " << k;
        EXPECT_GE(hi[k], x + r) << "frame " << f << " element " << i << " axis " << k;
        EXPECT_NEAR(c[3 + k], x, 1e-9 * std::abs(x));
        a[k] = std::min(a[k], c[3 + k] - r);
        b[k] = std::max(b[k], c[3 + k] + r);
      }
    }
    for (int k = 1; k < 3; ++k) {  // tight: the outermost element touches it
      EXPECT_NEAR(lo[k], a[k], 1e-9 * std::abs(a[k]));
      EXPECT_NEAR(hi[k], b[k], 1e-9 * std::abs(b[k]));
    }
  }
  // no element (or no finite position): the StaticData box
  StaticData e = make_static();
  e.n = 0;
  e.id.clear();
  e.tube.clear();
  e.radius.clear();
  {
    LammpsDump dump((dir / "empty.dump").string(), e);
    FrameData fd(0);
    dump.write_frame(fd.frame);
  }
  EXPECT_NE(slurp(dir / "empty.dump").find("ITEM: BOX BOUNDS ss ss ss\n-1 4\n-2 5\n-3 6\n"), std::string::npos);
}
