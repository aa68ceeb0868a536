#pragma once
// One CSV row per measured case for the benches' `--csv FILE` (docs/bench_*.csv, plotted by
// scripts/plot_docs.py): the header is written when the file is new or empty, and a file that
// already has another header is refused, so rows of different benches or versions never mix.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <Kokkos_Core.hpp>

namespace splatsim::bench {

class CsvRows {
 public:
  CsvRows() = default;  // no file: row() does nothing
  CsvRows(const std::string& path, const std::string& header) : path_(path) {
    if (path.empty()) return;
    std::string first;
    {
      std::ifstream in(path);
      std::getline(in, first);
    }
    if (!first.empty() && first != header) {
      std::fprintf(stderr, "%s: has the header\n  %s\nnot this bench's\n  %s\n", path.c_str(), first.c_str(), header.c_str());
      std::exit(2);
    }
    out_.open(path, std::ios::app);
    if (!out_) {
      std::fprintf(stderr, "%s: cannot write\n", path.c_str());
      std::exit(2);
    }
    if (first.empty()) out_ << header << "\n";
  }
  template <class... T>
  void row(const T&... values) {
    if (!out_.is_open()) return;
    std::ostringstream line;
    line.precision(6);
    int k = 0;
    ((line << (k++ ? "," : "") << values), ...);
    out_ << line.str() << "\n";
    out_.flush();
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
};

// The OpenMP threads (or the device's concurrency) the bench ran with.
inline int threads() { return Kokkos::DefaultExecutionSpace().concurrency(); }

}  // namespace splatsim::bench
