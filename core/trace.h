// A timeline of where a frame's time goes: one span per pass (every ScopedPassTimer) and per
// parallel task (TraceTask in the passes' oneTBB bodies), on the thread that ran it, written as a
// Chrome trace-event file (JSON, "X" complete events; loads in Perfetto and chrome://tracing).
//
// Recording is off unless a TraceRecorder is active (TraceRecorder::Start). Off, a span costs one
// relaxed atomic load. On, each thread appends to its own buffer (no lock after its first span),
// so spans never serialise the workers. Spans are for the passes' task bodies, never inside a
// kernel (kernels do not allocate, and a buffer may grow here).
// Times are microseconds since Start, from std::chrono::steady_clock. Threads are numbered in
// the order they first record (tid 0 is the first), and named "thread N".
// Thread safety: Start/Stop/WriteJson from one controlling thread while no span is open;
// spans from any thread.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace gloam {

class TraceRecorder {
 public:
  TraceRecorder();
  ~TraceRecorder();
  // Makes this the active recorder (at most one in a process) and clears what it held.
  void Start();
  // No further spans are recorded.
  void Stop();
  // The Chrome trace-event JSON of every span recorded between Start and Stop. Throws InputError
  // naming `path` when it cannot be written (written to a temporary file, then renamed).
  void WriteJson(const std::string& path) const;
  std::string Json() const;
  size_t SpanCount() const;

  // For TraceSpan: the active recorder, or null.
  static TraceRecorder* Active() { return active_.load(std::memory_order_relaxed); }
  void Add(const char* category, std::string name, double beginUs, double endUs);
  double NowUs() const;

 private:
  struct Span {
    const char* category;
    std::string name;
    double beginUs, durUs;
  };
  struct ThreadBuffer {
    int tid = 0;
    std::vector<Span> spans;
  };
  ThreadBuffer* ThisThread();
  static std::atomic<TraceRecorder*> active_;
  std::chrono::steady_clock::time_point start_;
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<ThreadBuffer>> buffers_;
  uint64_t generation_ = 0;
};

// A span from construction to destruction on the calling thread, when a recorder is active.
class TraceSpan {
 public:
  TraceSpan(const char* category, const char* name) : recorder_(TraceRecorder::Active()) {
    if (recorder_) {
      category_ = category;
      name_ = name;
      begin_ = recorder_->NowUs();
    }
  }
  TraceSpan(const char* category, std::string name) : recorder_(TraceRecorder::Active()) {
    if (recorder_) {
      category_ = category;
      owned_ = std::move(name);
      begin_ = recorder_->NowUs();
    }
  }
  ~TraceSpan() {
    if (recorder_) recorder_->Add(category_, name_ ? std::string(name_) : std::move(owned_), begin_, recorder_->NowUs());
  }
  TraceSpan(const TraceSpan&) = delete;
  TraceSpan& operator=(const TraceSpan&) = delete;

 private:
  TraceRecorder* recorder_;
  const char* category_ = nullptr;
  const char* name_ = nullptr;
  std::string owned_;
  double begin_ = 0;
};

// One parallel task of a pass (category "task"): TraceTask t("raster.tile");
class TraceTask : public TraceSpan {
 public:
  explicit TraceTask(const char* name) : TraceSpan("task", name) {}
};

}  // namespace gloam
