// XDMF "Temporal" collection that lets ParaView read the H5MD trajectory
// written by H5mdWriter: one Grid per frame, a Polyvertex of the n elements,
// geometry and per-frame attributes as hyperslabs of the H5MD value datasets.
//
// Written as XDMF 2: open it in ParaView with "XDMF Reader" (checked with
// ParaView 5.11). ParaView's "Xdmf3 Reader S/T" read HyperSlab data items as
// empty grids, and the Xdmf3-only hyperslab syntax breaks the XDMF 2 reader.
// For glyphs: orient by 'axis' (the tube direction), scale by 'tube_radius'.
#pragma once

#include <cstddef>
#include <string>

namespace cntdem::io {

class XdmfWriter {
 public:
  // h5_filename is written as given and resolved by readers relative to the
  // directory of xdmf_path, so pass the bare file name of the .h5 beside it.
  // Writes an empty collection at once, so an unwritable path throws here.
  XdmfWriter(const std::string& xdmf_path, const std::string& h5_filename, std::size_t n);

  // Records that the H5MD file now holds one more frame. The file on disk
  // is rewritten (temp file, then rename: always valid) when the frame count
  // has doubled since the last rewrite, so the cost per frame is O(1)
  // amortised; between rewrites the file lists the frames of the last one
  // (at least half of them). flush() brings it up to date.
  void add_frame(long step, double time);
  // Rewrites the file if frames were added since the last rewrite: at the
  // end of a run, however it ends, and wherever a reader should see them all.
  void flush();

  std::size_t frames() const { return frames_; }
  std::size_t frames_on_disk() const { return frames_on_disk_; }
  std::size_t rewrites() const { return rewrites_; }

 private:
  void rewrite() const;

  std::string path_;
  std::string source_;  // "<h5 file>:/particles/tubes/"
  std::string n_;
  std::size_t frames_ = 0;
  std::size_t frames_on_disk_ = 0;
  std::size_t rewrites_ = 0;
  std::string grids_;  // the frames' Grid elements, built once each
};

}  // namespace cntdem::io
