#include "io/thermo_log.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace cntdem::io {
namespace {

constexpr int kStepWidth = 12;
constexpr int kValueWidth = 16;  // fits %.8e with a sign and a 3-digit exponent

}  // namespace

ThermoLog::ThermoLog(const std::string& path, const std::vector<std::string>& columns) : path_(path) {
  file_.reset(std::fopen(path.c_str(), "w"));
  if (!file_) throw std::runtime_error(path + ": cannot create file: " + std::strerror(errno));
  write_header(columns);
}

ThermoLog::ThermoLog(std::FILE* file, const std::string& path, const std::vector<std::string>& columns)
    : path_(path), file_(file) {
  if (!file_) throw std::invalid_argument("ThermoLog: no stream for " + path);
  write_header(columns);
}

void ThermoLog::write_header(const std::vector<std::string>& columns) {
  for (const std::string& c : columns)
    if (c.empty() || c.find_first_of(" \t\n") != std::string::npos)
      throw std::invalid_argument("ThermoLog: column name '" + c + "' is empty or has white space");
  std::FILE* out = file_.get();
  // '#' takes the first character of the step column so data lines line up.
  std::fprintf(out, "#%*s", kStepWidth - 1, "step");
  for (const std::string& c : columns) {
    widths_.push_back(std::max(kValueWidth, static_cast<int>(c.size())));
    std::fprintf(out, " %*s", widths_.back(), c.c_str());
  }
  std::fputc('\n', out);
  flush();
}

void ThermoLog::write(long step, const std::vector<double>& values) {
  if (values.size() != widths_.size())
    throw std::invalid_argument("ThermoLog: " + std::to_string(values.size()) + " values for " +
                                std::to_string(widths_.size()) + " columns");
  std::FILE* out = file_.get();
  std::fprintf(out, "%*ld", kStepWidth, step);
  for (std::size_t i = 0; i < values.size(); ++i) std::fprintf(out, " %*.8e", widths_[i], values[i]);
  std::fputc('\n', out);
  flush();
}

void ThermoLog::note(const std::string& text) {
  std::string line = text;
  for (char& c : line)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  std::fprintf(file_.get(), "# %s\n", line.c_str());
  flush();
}

void ThermoLog::flush() {
  if (std::fflush(file_.get()) != 0 || std::ferror(file_.get()))
    throw std::runtime_error(path_ + ": cannot write: " + std::strerror(errno));
}

}  // namespace cntdem::io
