#pragma once
// Byte counts and large counts for messages: decimal units, 3 significant digits.
#include <cstdio>
#include <string>

namespace splatsim {

// "97.4 GB", "512 kB", "12 B".
inline std::string format_bytes(double b) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (b >= 999.5 && u < 6) b /= 1000, ++u;
  char buf[32];
  if (u == 0) std::snprintf(buf, sizeof buf, "%.0f B", b);
  else std::snprintf(buf, sizeof buf, "%.3g %s", b, units[u]);
  return buf;
}

// "5600", "1.02e+09": whole below a million, else 3 significant digits.
inline std::string format_count(double n) {
  char buf[32];
  if (n < 1e6) std::snprintf(buf, sizeof buf, "%.0f", n);
  else std::snprintf(buf, sizeof buf, "%.3g", n);
  return buf;
}

}  // namespace splatsim
