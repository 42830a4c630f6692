// Checkpoint files: the full state of a run at the start of a step, so that a
// restarted run continues bit for bit. HDF5 through the C API, like the H5MD
// trajectory. Layout (format version 1):
//
//   /            attributes format = "cntdem-checkpoint", version, program_version,
//                git_hash, created, content_hash (FNV-1a 64, hex), views (names, one a line)
//   /run         attributes step, dt_ps, time_ps, stage_index, stage_start, last_frame_step
//   /run/integrator  one float64 attribute per integrator value (last_move_dt, FIRE's dt, ...)
//   /run/history uint8: JSON text of the stage records so far
//   /scene       uint8: the scene text; attribute hash (FNV-1a 64 of the text, hex)
//   /views/NAME  one dataset per registered state View: float64 or int64, [n] or [n, k]
//
// Corruption is reported, never read: every dataset is chunked with HDF5's
// Fletcher32 checksum, the file uses the HDF5 1.8+ format whose metadata
// (superblock, object headers, attributes) carry checksums, and the content
// hash over every value read back catches whatever is left. A checkpoint is
// written to PATH.tmp and renamed over PATH only once complete, so a crash
// mid-write never destroys the previous checkpoint.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace cntdem::io {

// A checkpoint that cannot be used: names the file and what is wrong.
class CheckpointError : public std::runtime_error {
 public:
  CheckpointError(const std::string& file, const std::string& what)
      : std::runtime_error("checkpoint " + file + ": " + what) {}
};

// One state array, flattened row-major.
struct CheckpointArray {
  std::string name;                // e.g. "element.x", "bond.incremental.shear_force"
  std::vector<std::size_t> shape;  // [n] or [n, k]
  bool is_integer = false;
  std::vector<double> real;           // when !is_integer
  std::vector<std::int64_t> integer;  // when is_integer
  std::size_t size() const;           // product of shape
};

struct CheckpointData {
  static constexpr int kFormatVersion = 1;
  int version = kFormatVersion;
  std::string program_version, git_hash, created;
  std::string scene_text;
  long step = 0;            // the state is at the start of this step (forces not yet computed)
  double dt = 0, time = 0;  // ps
  int stage_index = 0;      // protocol stage the step belongs to
  long stage_start = 0;     // first step of that stage
  // the integrator's state between steps, by name (e.g. last_move_dt, FIRE's dt)
  std::vector<std::pair<std::string, double>> integrator;
  long last_frame_step = -1;   // last trajectory frame written before the checkpoint
  std::string history = "[]";  // JSON array: the stage records of the run so far
  std::vector<CheckpointArray> arrays;

  const CheckpointArray* find(const std::string& name) const;
};

// FNV-1a 64-bit hash of a byte range, continuing from `h`.
std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t h = 0xcbf29ce484222325ULL);
// The hash of a scene text, as 16 hex digits.
std::string scene_hash(const std::string& text);

// Writes `data` to path + ".tmp", then renames it to `path`. Throws
// std::runtime_error naming the file on failure; `path` is then untouched.
void write_checkpoint(const std::string& path, const CheckpointData& data);

// Reads and verifies a checkpoint. Throws CheckpointError naming the file and
// the problem: missing, not HDF5 (truncated?), not a checkpoint, another
// format version, a corrupt part.
CheckpointData read_checkpoint(const std::string& path);

}  // namespace cntdem::io
