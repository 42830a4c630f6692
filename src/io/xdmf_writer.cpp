#include "io/xdmf_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include "io/output_folder.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace cntdem::io {
namespace {

// Stands in the stored grids for the current frame count, which every
// hyperslab's source Dimensions names and which grows with each frame.
// A control character cannot occur in XML text, so it never collides.
constexpr char kFrames = '\x01';

constexpr const char* kHead =
    "<?xml version=\"1.0\" ?>\n"
    "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    "<Xdmf Version=\"2.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
    "  <Domain>\n"
    "    <Grid Name=\"tubes\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
constexpr const char* kTail = "    </Grid>\n  </Domain>\n</Xdmf>\n";

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (static_cast<unsigned char>(c) < 0x20)
      throw std::invalid_argument("XdmfWriter: control character in file name '" + s + "'");
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string io_error(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

}  // namespace

XdmfWriter::XdmfWriter(const std::string& xdmf_path, const std::string& h5_filename, std::size_t n)
    : path_(xdmf_path), source_(xml_escape(h5_filename) + ":/particles/tubes/"), n_(std::to_string(n)) {
  rewrite();
}

void XdmfWriter::add_frame(long step, double time) {
  const std::string k = std::to_string(frames_);
  char t[32];
  std::snprintf(t, sizeof t, "%.15g", time);

  std::string& g = grids_;
  // Frame k of a time-dependent [frames, n, 3] value dataset.
  auto slab = [&](const char* element) {
    g += "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"1 ";
    g += n_ + " 3\" Type=\"HyperSlab\">\n            <DataItem Dimensions=\"3 3\" Format=\"XML\">";
    g += k + " 0 0 1 1 1 1 " + n_ + " 3</DataItem>\n            <DataItem Dimensions=\"";
    g += kFrames;
    g += " " + n_ + " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">";
    g += source_ + element + "/value</DataItem>\n          </DataItem>\n";
  };
  auto vector = [&](const char* element) {
    g += std::string("        <Attribute Name=\"") + element + "\" AttributeType=\"Vector\" Center=\"Node\">\n";
    slab(element);
    g += "        </Attribute>\n";
  };
  // A time-independent per-element dataset [n].
  auto fixed = [&](const char* name, const char* dataset, const char* type, const char* precision) {
    g += std::string("        <Attribute Name=\"") + name +
         "\" AttributeType=\"Scalar\" Center=\"Node\">\n          <DataItem Dimensions=\"";
    g += n_ + "\" NumberType=\"" + type + "\" Precision=\"" + precision + "\" Format=\"HDF\">";
    g += source_ + dataset + "</DataItem>\n        </Attribute>\n";
  };

  g += "      <Grid Name=\"step " + std::to_string(step) + "\" GridType=\"Uniform\">\n";
  g += std::string("        <Time Value=\"") + t + "\"/>\n";
  g += "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + n_ +
       "\" NodesPerElement=\"1\"/>\n        <Geometry GeometryType=\"XYZ\">\n";
  slab("position");
  g += "        </Geometry>\n";
  fixed("radius", "radius", "Float", "8");
  fixed("tube_radius", "tube_radius", "Float", "8");
  fixed("tube", "species", "Int", "4");
  fixed("id", "id", "Int", "8");
  vector("velocity");
  vector("axis");
  g += "      </Grid>\n";

  ++frames_;
  // Doubling keeps the total rewrite cost linear in the number of frames.
  if (frames_ >= 2 * frames_on_disk_) flush();
}

void XdmfWriter::flush() {
  if (frames_ == frames_on_disk_ && frames_ > 0) return;
  rewrite();
  frames_on_disk_ = frames_;
  ++rewrites_;
}

void XdmfWriter::rewrite() const {
  // Write beside the target, then rename: readers never see a partial file.
  // Created exclusively, never through a link planted under the temp name.
  const std::string tmp = path_ + ".tmp";
  remove_for_exclusive_create(tmp);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  std::FILE* f = fd >= 0 ? ::fdopen(fd, "w") : nullptr;
  if (!f) {
    const std::string msg = io_error(tmp, "cannot create file");
    if (fd >= 0) ::close(fd);
    throw std::runtime_error(msg);
  }

  const std::string frames = std::to_string(frames_);
  bool ok = std::fputs(kHead, f) >= 0;
  for (std::size_t begin = 0; ok && begin < grids_.size();) {
    std::size_t end = grids_.find(kFrames, begin);
    if (end == std::string::npos) end = grids_.size();
    ok = std::fwrite(grids_.data() + begin, 1, end - begin, f) == end - begin;
    if (ok && end < grids_.size()) ok = std::fputs(frames.c_str(), f) >= 0;
    begin = end + 1;
  }
  ok = ok && std::fputs(kTail, f) >= 0;

  if (std::fclose(f) != 0 || !ok) {
    const std::string msg = io_error(tmp, "cannot write file");
    std::remove(tmp.c_str());
    throw std::runtime_error(msg);
  }
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) {
    const std::string msg = io_error(path_, "cannot replace file");
    std::remove(tmp.c_str());
    throw std::runtime_error(msg);
  }
}

}  // namespace cntdem::io
