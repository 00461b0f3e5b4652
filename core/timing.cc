#include "core/timing.h"

#include <cstdio>

namespace gloam {

void PassTimes::Add(const std::string& pass, double ms) {
  for (PassTime& e : entries_) {
    if (e.pass == pass) {
      e.milliseconds += ms;
      return;
    }
  }
  entries_.push_back({pass, ms});
}

double PassTimes::Total() const {
  double t = 0;
  for (const PassTime& e : entries_) t += e.milliseconds;
  return t;
}

std::string PassTimes::Table() const {
  std::string s;
  char line[160];
  std::snprintf(line, sizeof line, "%-24s %10s %7s\n", "pass", "ms", "share");
  s += line;
  const double total = Total();
  for (const PassTime& e : entries_) {
    std::snprintf(line, sizeof line, "%-24s %10.3f %6.1f%%\n", e.pass.c_str(), e.milliseconds,
                  total > 0 ? 100.0 * e.milliseconds / total : 0.0);
    s += line;
  }
  std::snprintf(line, sizeof line, "%-24s %10.3f\n", "total", total);
  s += line;
  return s;
}

}  // namespace gloam
