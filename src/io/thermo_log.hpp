// Fixed-column text log of scalar quantities, one line per call:
//   #       step         time[ps]       E_bond[eV] ...
//            100   1.00000000e-01   3.14159265e+00 ...
// Columns are at least 16 characters wide (wider for longer names) and
// separated by a space; every line is flushed so `tail -f` follows a run.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace cntdem::io {

class ThermoLog {
 public:
  // Creates (truncates) the file and writes the header; `columns_with_units`
  // names the value columns after 'step', e.g. "E_bond[eV]". Names must not
  // contain white space, so that the header splits like the data lines.
  ThermoLog(const std::string& path, const std::vector<std::string>& columns_with_units);
  // The same on a stream already opened for writing (taken over and closed
  // here); `path` names it in errors.
  ThermoLog(std::FILE* file, const std::string& path, const std::vector<std::string>& columns_with_units);

  // Writes one line; values.size() must equal the number of columns.
  void write(long step, const std::vector<double>& values);
  // Writes one comment line "# <text>" (an event, e.g. a bond that broke);
  // control characters in the text become '?', so it stays one line.
  void note(const std::string& text);

 private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };

  void flush();
  void write_header(const std::vector<std::string>& columns);

  std::string path_;
  std::vector<int> widths_;
  std::unique_ptr<std::FILE, Closer> file_;
};

}  // namespace cntdem::io
