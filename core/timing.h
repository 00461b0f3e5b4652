// Per-pass wall-clock times of one frame, in the order the passes ran. Not thread-safe: one
// PassTimes per frame, written by the thread that drives the frame.
#pragma once
#include <chrono>
#include <string>
#include <vector>

#include "core/trace.h"

namespace gloam {

struct PassTime {
  std::string pass;
  double milliseconds = 0;
};

class PassTimes {
 public:
  void Add(const std::string& pass, double ms);
  const std::vector<PassTime>& entries() const { return entries_; }
  double Total() const;
  // A fixed-width table: pass, ms, share of the total.
  std::string Table() const;

 private:
  std::vector<PassTime> entries_;
};

// Adds the time from construction to destruction to `times` under `pass`, and records a "pass"
// span of that name on the active trace (core/trace.h), if any.
class ScopedPassTimer {
 public:
  ScopedPassTimer(PassTimes* times, std::string pass)
      : times_(times), pass_(std::move(pass)), span_("pass", pass_), start_(std::chrono::steady_clock::now()) {}
  ~ScopedPassTimer() {
    if (times_) {
      const auto d = std::chrono::steady_clock::now() - start_;
      times_->Add(pass_, std::chrono::duration<double, std::milli>(d).count());
    }
  }

 private:
  PassTimes* times_;
  std::string pass_;
  TraceSpan span_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace gloam
