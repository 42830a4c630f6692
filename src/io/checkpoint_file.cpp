#include "io/checkpoint_file.hpp"

#include "io/hdf5_util.hpp"
#include "io/output_folder.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>

namespace cntdem::io {
namespace {

constexpr const char* kFormat = "cntdem-checkpoint";
// Chunks of at most this many bytes (HDF5 caps a chunk at 4 GiB).
constexpr std::size_t kChunkBytes = std::size_t(64) << 20;

std::string hex64(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

template <class T>
std::uint64_t hash_value(std::uint64_t h, const T& v) {
  return fnv1a64(&v, sizeof v, h);
}
std::uint64_t hash_string(std::uint64_t h, const std::string& s) {
  h = hash_value(h, static_cast<std::uint64_t>(s.size()));
  return fnv1a64(s.data(), s.size(), h);
}

// Hash of every value a checkpoint carries, in a fixed order.
std::uint64_t content_hash(const CheckpointData& d) {
  std::uint64_t h = fnv1a64(kFormat, std::strlen(kFormat));
  h = hash_value(h, static_cast<std::int64_t>(d.version));
  h = hash_value(h, static_cast<std::int64_t>(d.step));
  h = hash_value(h, d.dt);
  h = hash_value(h, d.time);
  h = hash_value(h, static_cast<std::int64_t>(d.stage_index));
  h = hash_value(h, static_cast<std::int64_t>(d.stage_start));
  for (const auto& [name, v] : d.integrator) {
    h = hash_string(h, name);
    h = hash_value(h, v);
  }
  h = hash_value(h, static_cast<std::int64_t>(d.last_frame_step));
  h = hash_string(h, d.scene_text);
  h = hash_string(h, d.history);
  for (const CheckpointArray& a : d.arrays) {
    h = hash_string(h, a.name);
    h = hash_value(h, static_cast<std::int64_t>(a.is_integer));
    for (std::size_t e : a.shape) h = hash_value(h, static_cast<std::uint64_t>(e));
    h = a.is_integer ? fnv1a64(a.integer.data(), a.integer.size() * sizeof(std::int64_t), h)
                     : fnv1a64(a.real.data(), a.real.size() * sizeof(double), h);
  }
  return h;
}

bool valid_name(const std::string& n) {
  return !n.empty() && n != "." && n != ".." && n.find_first_of("/\n") == std::string::npos;
}

// One open checkpoint file; every failure throws through `fail`.
class File {
 public:
  File(std::string path, std::function<void(const std::string&)> fail)
      : path_(std::move(path)), fail_(std::move(fail)) {}

  template <class T>
  T check(T result, const std::string& what) const {
    if (result < 0) fail_(what + ": " + hdf5_reason());
    return result;
  }
  Handle own(hid_t id, const std::string& what) const { return Handle(check(id, what)); }

  Handle file;

  // ---- writing ----
  void create() {
    Handle fapl = own(H5Pcreate(H5P_FILE_ACCESS), "create file access property list");
    // the 1.8+ format: checksummed superblock, object headers and attributes
    check(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST), "set the file format");
#if H5_VERSION_GE(1, 10, 7)
    check(H5Pset_file_locking(fapl, false, true), "disable file locking");
#endif
    remove_for_exclusive_create(path_);  // never through a link planted under the temp name
    file = own(H5Fcreate(path_.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl), "cannot create file");
  }
  Handle group(hid_t parent, const char* name) {
    return own(H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), std::string("create group ") + name);
  }
  void attr(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const void* value) {
    Handle s = own(H5Screate(H5S_SCALAR), "create dataspace");
    Handle a =
        own(H5Acreate2(obj, name, file_type, s, H5P_DEFAULT, H5P_DEFAULT), std::string("create attribute ") + name);
    check(H5Awrite(a, mem_type, value), std::string("write attribute ") + name);
  }
  void attr_int(hid_t obj, const char* name, std::int64_t v) { attr(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v); }
  void attr_double(hid_t obj, const char* name, double v) { attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v); }
  void attr_string(hid_t obj, const char* name, const std::string& v) {
    Handle t = own(H5Tcopy(H5T_C_S1), "copy string type");
    check(H5Tset_size(t, v.size() + 1), "set string size");
    check(H5Tset_strpad(t, H5T_STR_NULLTERM), "set string padding");
    attr(obj, name, t, t, v.c_str());
  }
  // A chunked dataset with the Fletcher32 checksum filter.
  void array(hid_t parent, const std::string& name, const std::vector<std::size_t>& shape, hid_t file_type,
             hid_t mem_type, const void* data, std::size_t elem_bytes) {
    std::vector<hsize_t> dims(shape.begin(), shape.end()), max = dims, chunk = dims;
    max[0] = H5S_UNLIMITED;  // lets an empty array have a chunk
    std::size_t row = elem_bytes;
    for (std::size_t k = 1; k < shape.size(); ++k) row *= shape[k];
    chunk[0] = static_cast<hsize_t>(std::max<std::size_t>(1, std::min<std::size_t>(shape[0], kChunkBytes / row)));
    Handle s = own(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data()), "create dataspace");
    Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), "create dataset property list");
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "set chunks of " + name);
    check(H5Pset_fletcher32(dcpl), "set checksum filter of " + name);
    Handle d =
        own(H5Dcreate2(parent, name.c_str(), file_type, s, H5P_DEFAULT, dcpl, H5P_DEFAULT), "create dataset " + name);
    if (shape[0] > 0) check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset " + name);
  }
  void text(hid_t parent, const char* name, const std::string& t) {
    array(parent, name, {t.size()}, H5T_STD_U8LE, H5T_NATIVE_UCHAR, t.data(), 1);
  }

  // ---- reading ----
  void open() {
    Handle fapl = own(H5Pcreate(H5P_FILE_ACCESS), "create file access property list");
#if H5_VERSION_GE(1, 10, 7)
    check(H5Pset_file_locking(fapl, false, true), "disable file locking");
#endif
    const hid_t f = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, fapl);
    if (f < 0) fail_("cannot be opened as HDF5 (truncated or corrupt?): " + hdf5_reason());
    file = Handle(f);
  }
  Handle open_attr(hid_t obj, const std::string& where, const char* name, H5T_class_t cls) const {
    if (H5Aexists(obj, name) <= 0) fail_("corrupt or incomplete: attribute " + where + "@" + name + " is missing");
    Handle a = own(H5Aopen(obj, name, H5P_DEFAULT), "open attribute " + where + "@" + name);
    Handle t = own(H5Aget_type(a), "attribute type");
    if (H5Tget_class(t) != cls) fail_("corrupt: attribute " + where + "@" + name + " has the wrong type");
    return a;
  }
  std::int64_t read_int(hid_t obj, const std::string& where, const char* name) const {
    Handle a = open_attr(obj, where, name, H5T_INTEGER);
    std::int64_t v = 0;
    check(H5Aread(a, H5T_NATIVE_INT64, &v), "read attribute " + where + "@" + name);
    return v;
  }
  double read_double(hid_t obj, const std::string& where, const char* name) const {
    Handle a = open_attr(obj, where, name, H5T_FLOAT);
    double v = 0;
    check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "read attribute " + where + "@" + name);
    return v;
  }
  std::string read_string(hid_t obj, const std::string& where, const char* name) const {
    Handle a = open_attr(obj, where, name, H5T_STRING);
    Handle t = own(H5Aget_type(a), "attribute type");
    if (H5Tis_variable_str(t) > 0) fail_("corrupt: attribute " + where + "@" + name + " is not a fixed-length string");
    const std::size_t n = H5Tget_size(t);
    if (n == 0 || n > (std::size_t(1) << 30)) fail_("corrupt: attribute " + where + "@" + name + " has a bad size");
    std::string s(n, '\0');
    check(H5Aread(a, t, s.data()), "read attribute " + where + "@" + name);
    s.resize(std::strlen(s.c_str()));
    return s;
  }
  Handle open_group(const char* name) const {
    if (H5Lexists(file, name, H5P_DEFAULT) <= 0)
      fail_(std::string("corrupt or incomplete: group ") + name + " is missing");
    return own(H5Gopen2(file, name, H5P_DEFAULT), std::string("open group ") + name);
  }
  // Reads a dataset of the given class; returns its shape.
  std::vector<std::size_t> read_array(hid_t parent, const std::string& where, const std::string& name, H5T_class_t cls,
                                      hid_t mem_type, std::size_t elem_bytes, std::vector<unsigned char>& out) const {
    if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0)
      fail_("corrupt or incomplete: dataset " + where + " is missing");
    Handle d = own(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "open dataset " + where);
    Handle t = own(H5Dget_type(d), "dataset type of " + where);
    if (H5Tget_class(t) != cls) fail_("corrupt: dataset " + where + " has the wrong type");
    Handle s = own(H5Dget_space(d), "dataspace of " + where);
    const int rank = check(H5Sget_simple_extent_ndims(s), "rank of " + where);
    if (rank < 1 || rank > 2) fail_("corrupt: dataset " + where + " has rank " + std::to_string(rank));
    hsize_t dims[2] = {0, 0};
    check(H5Sget_simple_extent_dims(s, dims, nullptr), "shape of " + where);
    std::vector<std::size_t> shape(dims, dims + rank);
    std::size_t count = 1;
    for (std::size_t e : shape) count *= e;
    if (count > (std::size_t(1) << 36) / elem_bytes) fail_("corrupt: dataset " + where + " claims an impossible size");
    out.assign(count * elem_bytes, 0);
    if (count > 0)
      check(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
            "dataset " + where + " is corrupt (checksum or read error)");
    return shape;
  }
  std::string read_text(hid_t parent, const std::string& where, const char* name) const {
    std::vector<unsigned char> bytes;
    const auto shape = read_array(parent, where, name, H5T_INTEGER, H5T_NATIVE_UCHAR, 1, bytes);
    if (shape.size() != 1) fail_("corrupt: dataset " + where + " is not text");
    return std::string(bytes.begin(), bytes.end());
  }

 private:
  std::string path_;
  std::function<void(const std::string&)> fail_;
};

void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::size_t CheckpointArray::size() const {
  std::size_t n = 1;
  for (std::size_t e : shape) n *= e;
  return n;
}

const CheckpointArray* CheckpointData::find(const std::string& name) const {
  for (const auto& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string scene_hash(const std::string& text) { return hex64(fnv1a64(text.data(), text.size())); }

void write_checkpoint(const std::string& path, const CheckpointData& d) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string tmp = path + ".tmp";
  std::string names;
  for (const CheckpointArray& a : d.arrays) {
    if (!valid_name(a.name)) throw std::invalid_argument("write_checkpoint: bad array name '" + a.name + "'");
    if (a.shape.empty() || a.shape.size() > 2 || (a.is_integer ? a.integer.size() : a.real.size()) != a.size())
      throw std::invalid_argument("write_checkpoint: array '" + a.name + "' does not match its shape");
    names += a.name + "\n";
  }
  try {
    File f(tmp, [&](const std::string& what) { throw std::runtime_error(tmp + ": " + what); });
    f.create();
    f.attr_string(f.file, "format", kFormat);
    f.attr_int(f.file, "version", d.version);
    f.attr_string(f.file, "program_version", d.program_version);
    f.attr_string(f.file, "git_hash", d.git_hash);
    f.attr_string(f.file, "created", d.created);
    f.attr_string(f.file, "views", names);
    f.attr_string(f.file, "content_hash", hex64(content_hash(d)));
    {
      Handle run = f.group(f.file, "run");
      f.attr_int(run, "step", d.step);
      f.attr_double(run, "dt_ps", d.dt);
      f.attr_double(run, "time_ps", d.time);
      f.attr_int(run, "stage_index", d.stage_index);
      f.attr_int(run, "stage_start", d.stage_start);
      f.attr_int(run, "last_frame_step", d.last_frame_step);
      f.text(run, "history", d.history);
      std::string names;
      Handle integ = f.group(run, "integrator");
      for (const auto& [name, v] : d.integrator) {
        if (!valid_name(name)) throw std::invalid_argument("write_checkpoint: bad integrator name '" + name + "'");
        f.attr_double(integ, name.c_str(), v);
        names += name + "\n";
      }
      f.attr_string(integ, "names", names);
    }
    f.text(f.file, "scene", d.scene_text);
    {
      Handle scene = f.own(H5Dopen2(f.file, "scene", H5P_DEFAULT), "open scene");
      f.attr_string(scene, "hash", scene_hash(d.scene_text));
    }
    Handle views = f.group(f.file, "views");
    for (const CheckpointArray& a : d.arrays) {
      if (a.is_integer)
        f.array(views, a.name, a.shape, H5T_STD_I64LE, H5T_NATIVE_INT64, a.integer.data(), sizeof(std::int64_t));
      else
        f.array(views, a.name, a.shape, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, a.real.data(), sizeof(double));
    }
    views.reset();
    f.check(H5Fclose(f.file.release()), "close file");
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  fsync_path(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename the new checkpoint into place: " + why);
  }
}

CheckpointData read_checkpoint(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  auto fail = [&](const std::string& what) { throw CheckpointError(path, what); };
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail("does not exist");
  if (!std::filesystem::is_regular_file(path, ec)) fail("is not a regular file");
  if (std::filesystem::file_size(path, ec) == 0) fail("is empty (a write that never finished?)");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    fail("is not an HDF5 file (no HDF5 signature: truncated at the start, or another kind of file)");
  }
  File f(path, fail);
  f.open();
  CheckpointData d;
  if (H5Aexists(f.file, "format") <= 0 || f.read_string(f.file, "/", "format") != kFormat)
    fail("is an HDF5 file but not a cntdem checkpoint (no format = \"cntdem-checkpoint\" attribute)");
  const std::int64_t version = f.read_int(f.file, "/", "version");
  if (version != CheckpointData::kFormatVersion)
    fail("has format version " + std::to_string(version) + "; this build of cntdem reads version " +
         std::to_string(CheckpointData::kFormatVersion));
  d.version = static_cast<int>(version);
  d.program_version = f.read_string(f.file, "/", "program_version");
  d.git_hash = f.read_string(f.file, "/", "git_hash");
  d.created = f.read_string(f.file, "/", "created");
  const std::string names = f.read_string(f.file, "/", "views");
  const std::string stored_hash = f.read_string(f.file, "/", "content_hash");
  {
    Handle run = f.open_group("run");
    d.step = f.read_int(run, "/run", "step");
    d.dt = f.read_double(run, "/run", "dt_ps");
    d.time = f.read_double(run, "/run", "time_ps");
    // (an int in memory: a value that does not fit would wrap into a valid one)
    const std::int64_t stage_index = f.read_int(run, "/run", "stage_index");
    if (stage_index < 0 || stage_index > std::numeric_limits<int>::max())
      fail("/run@stage_index = " + std::to_string(stage_index) +
           " is not a stage index (0 <= s <= " + std::to_string(std::numeric_limits<int>::max()) + ")");
    d.stage_index = static_cast<int>(stage_index);
    d.stage_start = f.read_int(run, "/run", "stage_start");
    d.last_frame_step = f.read_int(run, "/run", "last_frame_step");
    d.history = f.read_text(run, "/run/history", "history");
    if (H5Lexists(run, "integrator", H5P_DEFAULT) <= 0) fail("corrupt or incomplete: group /run/integrator is missing");
    Handle integ = f.own(H5Gopen2(run, "integrator", H5P_DEFAULT), "open group /run/integrator");
    std::istringstream in(f.read_string(integ, "/run/integrator", "names"));
    for (std::string name; std::getline(in, name);) {
      if (!valid_name(name) || name == "names") fail("corrupt: bad integrator value name '" + name + "'");
      d.integrator.emplace_back(name, f.read_double(integ, "/run/integrator", name.c_str()));
    }
  }
  d.scene_text = f.read_text(f.file, "/scene", "scene");
  {
    Handle views = f.open_group("views");
    std::istringstream in(names);
    for (std::string name; std::getline(in, name);) {
      if (!valid_name(name)) fail("corrupt: bad view name '" + name + "'");
      CheckpointArray a;
      a.name = name;
      const std::string where = "/views/" + name;
      if (H5Lexists(views, name.c_str(), H5P_DEFAULT) <= 0)
        fail("corrupt or incomplete: dataset " + where + " is missing");
      Handle ds = f.own(H5Dopen2(views, name.c_str(), H5P_DEFAULT), "open dataset " + where);
      Handle t = f.own(H5Dget_type(ds), "dataset type of " + where);
      a.is_integer = H5Tget_class(t) == H5T_INTEGER;
      std::vector<unsigned char> bytes;
      if (a.is_integer) {
        a.shape = f.read_array(views, where, name, H5T_INTEGER, H5T_NATIVE_INT64, sizeof(std::int64_t), bytes);
        a.integer.resize(a.size());
      } else {
        a.shape = f.read_array(views, where, name, H5T_FLOAT, H5T_NATIVE_DOUBLE, sizeof(double), bytes);
        a.real.resize(a.size());
      }
      if (!bytes.empty())
        std::memcpy(a.is_integer ? static_cast<void*>(a.integer.data()) : a.real.data(), bytes.data(), bytes.size());
      d.arrays.push_back(std::move(a));
    }
  }
  if (hex64(content_hash(d)) != stored_hash)
    fail("is corrupt: the content checksum does not match (stored " + stored_hash + ", computed " +
         hex64(content_hash(d)) + ")");
  return d;
}

}  // namespace cntdem::io
