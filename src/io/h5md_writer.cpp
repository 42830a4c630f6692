#include "io/h5md_writer.hpp"
#include "io/output_folder.hpp"
#include "io/hdf5_util.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <utility>

namespace cntdem::io {
namespace {

struct ElementSpec {
  const char* name;
  hsize_t dim;
  const char* unit;  // nullptr: dimensionless, no 'unit' attribute
};

// Time-dependent particle elements, in the order write_frame passes them.
constexpr ElementSpec kElements[] = {
    {"position", 3, "Angstrom"},         {"velocity", 3, "Angstrom ps-1"}, {"orientation", 4, nullptr},
    {"angular_velocity", 3, "rad ps-1"}, {"force", 3, "eV Angstrom-1"},    {"axis", 3, nullptr},
};
constexpr std::size_t kOrientation = 2;
constexpr std::size_t kAxis = 5;
constexpr const char* kParticles = "/particles/tubes";

// Step/time datasets grow in blocks of this many samples; values by one frame.
constexpr hsize_t kSeriesChunk = 1024;

static_assert(sizeof(std::array<long, 2>) == 2 * sizeof(long), "bonds must be contiguous");

void validate(const StaticData& d) {
  if (d.n == 0) throw std::invalid_argument("H5mdWriter: StaticData.n must be > 0");
  auto expect = [&](std::size_t size, const char* field) {
    if (size != d.n)
      throw std::invalid_argument(std::string("H5mdWriter: StaticData.") + field + " has " + std::to_string(size) +
                                  " entries, n = " + std::to_string(d.n));
  };
  expect(d.id.size(), "id");
  expect(d.tube.size(), "tube");
  expect(d.radius.size(), "radius");
  expect(d.tube_radius.size(), "tube_radius");
}

}  // namespace

struct H5mdWriter::Impl {
  struct Series {
    Handle step, time, value;
    hsize_t count = 0;
  };

  std::string path;
  hsize_t n = 0;
  hsize_t frames = 0;
  Handle file;                         // declared first: closed last
  Handle step, time;                   // shared by all particle elements via hard links
  std::vector<Handle> element_values;  // one per kElements entry
  Handle bonds_value;                  // the time-dependent connectivity's value (bonds_change)
  std::vector<std::array<long, 2>> bonds, bonds_now;
  Handle observables_group;  // created on first write_observables
  std::map<std::string, Series> observables;
  std::vector<double> axis;

  template <class T>
  T check(T result, const std::string& what) const {
    if (result < 0) throw std::runtime_error(path + ": " + what + ": " + hdf5_reason());
    return result;
  }
  Handle own(hid_t id, const std::string& what) const { return Handle(check(id, what)); }

  Handle group(const std::string& name) {
    return own(H5Gcreate2(file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name);
  }

  Handle space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& max = {}) {
    if (dims.empty()) return own(H5Screate(H5S_SCALAR), "create scalar dataspace");
    return own(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.empty() ? nullptr : max.data()),
               "create dataspace");
  }

  Handle string_type(std::size_t size) {
    Handle t = own(H5Tcopy(H5T_C_S1), "copy string type");
    check(H5Tset_size(t, size), "set string size");
    check(H5Tset_strpad(t, H5T_STR_NULLTERM), "set string padding");
    check(H5Tset_cset(t, H5T_CSET_UTF8), "set string character set");
    return t;
  }

  void attribute(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const std::vector<hsize_t>& dims,
                 const void* data) {
    Handle s = space(dims);
    Handle a =
        own(H5Acreate2(obj, name, file_type, s, H5P_DEFAULT, H5P_DEFAULT), std::string("create attribute ") + name);
    check(H5Awrite(a, mem_type, data), std::string("write attribute ") + name);
  }

  void string_attribute(hid_t obj, const char* name, const std::string& value) {
    Handle t = string_type(value.size() + 1);
    attribute(obj, name, t, t, {}, value.c_str());
  }

  // Fixed-length strings, each padded to the longest.
  void string_array_attribute(hid_t obj, const char* name, const std::vector<std::string>& values) {
    std::size_t width = 1;
    for (const auto& v : values) width = std::max(width, v.size() + 1);
    std::vector<char> buffer(width * values.size(), '\0');
    for (std::size_t i = 0; i < values.size(); ++i) values[i].copy(&buffer[i * width], width - 1);
    Handle t = string_type(width);
    attribute(obj, name, t, t, {values.size()}, buffer.data());
  }

  void int_attribute(hid_t obj, const char* name, const std::vector<int>& values, bool scalar) {
    const std::vector<hsize_t> dims = scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()};
    attribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT, dims, values.data());
  }

  Handle dataset(const std::string& name, hid_t file_type, hid_t mem_type, const std::vector<hsize_t>& dims,
                 const void* data, const char* unit = nullptr) {
    Handle s = space(dims);
    Handle d = own(H5Dcreate2(file, name.c_str(), file_type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   "create dataset " + name);
    if (H5Sget_simple_extent_npoints(s) > 0)
      check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset " + name);
    if (unit) string_attribute(d, "unit", unit);
    return d;
  }

  // Dataset [0, inner...] growing along its first axis.
  Handle extendable(const std::string& name, hid_t file_type, const std::vector<hsize_t>& inner, hsize_t chunk_rows,
                    const char* unit = nullptr) {
    std::vector<hsize_t> dims{0}, max{H5S_UNLIMITED}, chunk{chunk_rows};
    for (hsize_t d : inner) {
      dims.push_back(d);
      max.push_back(d);
      chunk.push_back(d);
    }
    Handle s = space(dims, max);
    Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), "create dataset property list");
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "set chunk size of " + name);
    Handle d =
        own(H5Dcreate2(file, name.c_str(), file_type, s, H5P_DEFAULT, dcpl, H5P_DEFAULT), "create dataset " + name);
    if (unit) string_attribute(d, "unit", unit);
    return d;
  }

  // Writes row `index` (shape `inner`) of an extendable dataset, growing it.
  void append(hid_t dset, hid_t mem_type, hsize_t index, const std::vector<hsize_t>& inner, const void* data) {
    std::vector<hsize_t> dims{index + 1}, start{index}, count{1};
    for (hsize_t d : inner) {
      dims.push_back(d);
      start.push_back(0);
      count.push_back(d);
    }
    check(H5Dset_extent(dset, dims.data()), "extend dataset");
    Handle fspace = own(H5Dget_space(dset), "get dataspace");
    check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), "select frame");
    Handle mspace = space(count);
    check(H5Dwrite(dset, mem_type, mspace, fspace, H5P_DEFAULT, data), "write frame");
  }

  void flush() { check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush"); }

  void write_h5md(const StaticData& d) {
    Handle h5md = group("/h5md");
    int_attribute(h5md, "version", {1, 1}, false);
    const char* user = std::getenv("USER");
    Handle author = group("/h5md/author");
    string_attribute(author, "name", user && *user ? user : "unknown");
    Handle creator = group("/h5md/creator");
    string_attribute(creator, "name", "cntdem");
    string_attribute(creator, "version", d.program_version);
    // The units module defines the 'unit' attributes used below.
    group("/h5md/modules");
    Handle units = group("/h5md/modules/units");
    int_attribute(units, "version", {1, 0}, false);
  }

  void write_particles(const StaticData& d) {
    group("/particles");
    group(kParticles);
    const std::string p = kParticles;

    Handle box = group(p + "/box");
    int_attribute(box, "dimension", {3}, true);
    std::vector<std::string> boundary;
    for (int k = 0; k < 3; ++k) boundary.push_back(d.periodic[k] ? "periodic" : "none");
    string_array_attribute(box, "boundary", boundary);
    std::array<double, 3> edges{};
    for (int k = 0; k < 3; ++k) edges[k] = d.box_hi[k] - d.box_lo[k];
    dataset(p + "/box/edges", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {3}, edges.data(), "Angstrom");
    dataset(p + "/box/offset", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {3}, d.box_lo.data(), "Angstrom");

    // H5MD allows plain datasets for time-independent elements.
    dataset(p + "/id", H5T_STD_I64LE, H5T_NATIVE_LONG, {n}, d.id.data());
    dataset(p + "/species", H5T_STD_I32LE, H5T_NATIVE_INT, {n}, d.tube.data());
    dataset(p + "/radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, d.radius.data(), "Angstrom");
    dataset(p + "/tube_radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, d.tube_radius.data(), "Angstrom");

    // All elements are sampled together, so one step/time pair serves all:
    // H5MD allows step and time to be hard links to another element's.
    for (const ElementSpec& e : kElements) {
      const std::string g = p + "/" + e.name;
      Handle grp = group(g);
      if (!step.valid()) {
        step = extendable(g + "/step", H5T_STD_I64LE, {}, kSeriesChunk);
        time = extendable(g + "/time", H5T_IEEE_F64LE, {}, kSeriesChunk, "ps");
      } else {
        check(H5Lcreate_hard(step, ".", grp, "step", H5P_DEFAULT, H5P_DEFAULT), "link " + g + "/step");
        check(H5Lcreate_hard(time, ".", grp, "time", H5P_DEFAULT, H5P_DEFAULT), "link " + g + "/time");
      }
      element_values.push_back(extendable(g + "/value", H5T_IEEE_F64LE, {n, e.dim}, 1, e.unit));
    }
    string_attribute(element_values[kOrientation], "convention",
                     "quaternion (w,x,y,z), scalar first, body-to-lab rotation");
    string_attribute(element_values[kAxis], "convention", "body x axis rotated to the lab frame (unit vector)");
  }

  void write_connectivity(const StaticData& d) {
    group("/connectivity");
    Handle bonds;
    if (d.bonds_change) {
      // Bonds can break: H5MD's time-dependent connectivity, sampled with the
      // particles (step and time are theirs, hard-linked); a broken bond's
      // row is (-1, -1), the fill value, so every frame has the same shape.
      bonds = group("/connectivity/bonds");
      check(H5Lcreate_hard(step, ".", bonds, "step", H5P_DEFAULT, H5P_DEFAULT), "link /connectivity/bonds/step");
      check(H5Lcreate_hard(time, ".", bonds, "time", H5P_DEFAULT, H5P_DEFAULT), "link /connectivity/bonds/time");
      bonds_value = extendable("/connectivity/bonds/value", H5T_STD_I64LE, {d.bonds.size(), 2}, 1);
      const long fill = -1;
      attribute(bonds_value, "fill_value", H5T_STD_I64LE, H5T_NATIVE_LONG, {}, &fill);
      this->bonds = d.bonds;
      bonds_now.resize(d.bonds.size());
    } else {
      bonds = dataset("/connectivity/bonds", H5T_STD_I64LE, H5T_NATIVE_LONG, {d.bonds.size(), 2}, d.bonds.data());
    }
    // H5MD 1.1 asks for an object reference to the particles group here
    // (h5py: f[f['/connectivity/bonds'].attrs['particles_group']]).
    hobj_ref_t ref;
    check(H5Rcreate(&ref, file, kParticles, H5R_OBJECT, -1), "reference particles group");
    attribute(bonds, "particles_group", H5T_STD_REF_OBJ, H5T_STD_REF_OBJ, {}, &ref);
  }

  void write_parameters(const StaticData& d) {
    group("/parameters");
    Handle t = string_type(d.scene_text.size() + 1);
    Handle scene = dataset("/parameters/scene", t, t, {}, d.scene_text.c_str());
    string_attribute(scene, "scene_name", d.scene_name);
    string_attribute(scene, "git_hash", d.git_hash);
  }

  Series& series(const std::string& name, const std::string& unit) {
    auto it = observables.find(name);
    if (it != observables.end()) return it->second;
    if (!observables_group.valid()) observables_group = group("/observables");
    const std::string g = "/observables/" + name;
    group(g);
    Series s;
    s.step = extendable(g + "/step", H5T_STD_I64LE, {}, kSeriesChunk);
    s.time = extendable(g + "/time", H5T_IEEE_F64LE, {}, kSeriesChunk, "ps");
    s.value = extendable(g + "/value", H5T_IEEE_F64LE, {}, kSeriesChunk, unit.empty() ? nullptr : unit.c_str());
    return observables.emplace(name, std::move(s)).first->second;
  }
};

H5mdWriter::H5mdWriter(const std::string& path, const StaticData& data) : impl_(std::make_unique<Impl>()) {
  validate(data);
  // We report every failure ourselves, as an exception.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Impl& m = *impl_;
  m.path = path;
  m.n = data.n;
  m.axis.resize(3 * data.n);

  Handle fapl = m.own(H5Pcreate(H5P_FILE_ACCESS), "create file access property list");
  m.check(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), "set file close degree");
#if H5_VERSION_GE(1, 10, 7)
  // Without this the writer's lock makes readers (h5py) fail during a run.
  m.check(H5Pset_file_locking(fapl, false, true), "disable file locking");
#endif
  // A new file, never one reached through a link planted under its name.
  remove_for_exclusive_create(path);
  m.file = m.own(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl), "cannot create file");

  m.write_h5md(data);
  m.write_particles(data);
  m.write_connectivity(data);
  m.write_parameters(data);
  m.flush();
}

H5mdWriter::~H5mdWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cntdem: %s\n", e.what());
  }
}

void H5mdWriter::write_frame(const Frame& f) {
  Impl& m = *impl_;
  if (!m.file.valid()) throw std::logic_error(m.path + ": write_frame after close");
  const double* data[] = {f.position, f.velocity, f.orientation, f.angular_velocity, f.force, m.axis.data()};
  for (std::size_t i = 0; i < kAxis; ++i)
    if (!data[i]) throw std::invalid_argument(std::string("H5mdWriter: Frame.") + kElements[i].name + " is null");

  // Body x axis in the lab frame: first column of the rotation matrix of q,
  // divided by |q|^2 so that it is a unit vector even for unnormalised q.
  for (std::size_t i = 0; i < m.n; ++i) {
    const double* q = f.orientation + 4 * i;
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double s = w * w + x * x + y * y + z * z;
    m.axis[3 * i + 0] = (w * w + x * x - y * y - z * z) / s;
    m.axis[3 * i + 1] = 2 * (x * y + w * z) / s;
    m.axis[3 * i + 2] = 2 * (x * z - w * y) / s;
  }

  for (std::size_t i = 0; i < m.element_values.size(); ++i)
    m.append(m.element_values[i], H5T_NATIVE_DOUBLE, m.frames, {m.n, kElements[i].dim}, data[i]);
  if (m.bonds_value.valid()) {
    if (!f.bond_intact) throw std::invalid_argument("H5mdWriter: Frame.bond_intact is null but bonds can break");
    for (std::size_t b = 0; b < m.bonds.size(); ++b)
      m.bonds_now[b] = f.bond_intact[b] ? m.bonds[b] : std::array<long, 2>{-1, -1};
    m.append(m.bonds_value, H5T_NATIVE_LONG, m.frames, {m.bonds.size(), 2}, m.bonds_now.data());
  }
  m.append(m.step, H5T_NATIVE_LONG, m.frames, {}, &f.step);
  m.append(m.time, H5T_NATIVE_DOUBLE, m.frames, {}, &f.time);
  ++m.frames;
  m.flush();
}

void H5mdWriter::write_observables(long step, double time, const std::vector<std::pair<std::string, double>>& values,
                                   const std::vector<std::string>& units) {
  Impl& m = *impl_;
  if (!m.file.valid()) throw std::logic_error(m.path + ": write_observables after close");
  if (!units.empty() && units.size() != values.size())
    throw std::invalid_argument("H5mdWriter: write_observables got " + std::to_string(values.size()) + " values but " +
                                std::to_string(units.size()) + " units");
  // Checked up front so that a bad name leaves no series half written.
  for (const auto& [name, value] : values)
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos)
      throw std::invalid_argument("H5mdWriter: bad observable name '" + name + "'");
  for (std::size_t i = 0; i < values.size(); ++i) {
    Impl::Series& s = m.series(values[i].first, units.empty() ? std::string() : units[i]);
    m.append(s.step, H5T_NATIVE_LONG, s.count, {}, &step);
    m.append(s.time, H5T_NATIVE_DOUBLE, s.count, {}, &time);
    m.append(s.value, H5T_NATIVE_DOUBLE, s.count, {}, &values[i].second);
    ++s.count;
  }
  m.flush();
}

std::size_t H5mdWriter::frames() const { return static_cast<std::size_t>(impl_->frames); }

const std::string& H5mdWriter::path() const { return impl_->path; }

void H5mdWriter::close() {
  Impl& m = *impl_;
  if (!m.file.valid()) return;
  // Release every object first so that the file really closes here.
  m.observables.clear();
  m.observables_group.reset();
  m.element_values.clear();
  m.bonds_value.reset();
  m.step.reset();
  m.time.reset();
  m.check(H5Fclose(m.file.release()), "close file");
}

}  // namespace cntdem::io
