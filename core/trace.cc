#include "core/trace.h"

#include "core/output_file.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/error.h"

namespace gloam {

std::atomic<TraceRecorder*> TraceRecorder::active_{nullptr};

TraceRecorder::TraceRecorder() : start_(std::chrono::steady_clock::now()) {}
TraceRecorder::~TraceRecorder() {
  TraceRecorder* self = this;
  active_.compare_exchange_strong(self, nullptr);
}

void TraceRecorder::Start() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    buffers_.clear();
    ++generation_;
    start_ = std::chrono::steady_clock::now();
  }
  active_.store(this, std::memory_order_release);
}

void TraceRecorder::Stop() {
  TraceRecorder* self = this;
  active_.compare_exchange_strong(self, nullptr);
}

double TraceRecorder::NowUs() const {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start_).count();
}

TraceRecorder::ThreadBuffer* TraceRecorder::ThisThread() {
  struct Cache {
    const TraceRecorder* owner = nullptr;
    uint64_t generation = 0;
    ThreadBuffer* buffer = nullptr;
  };
  thread_local Cache cache;
  if (cache.owner == this && cache.generation == generation_) return cache.buffer;
  std::lock_guard<std::mutex> lock(mutex_);
  buffers_.push_back(std::make_unique<ThreadBuffer>());
  ThreadBuffer* b = buffers_.back().get();
  b->tid = int(buffers_.size() - 1);
  b->spans.reserve(4096);
  cache = {this, generation_, b};
  return b;
}

void TraceRecorder::Add(const char* category, std::string name, double beginUs, double endUs) {
  ThisThread()->spans.push_back({category, std::move(name), beginUs, endUs - beginUs});
}

size_t TraceRecorder::SpanCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  size_t n = 0;
  for (const auto& b : buffers_) n += b->spans.size();
  return n;
}

namespace {
void AppendEscaped(std::string& out, const std::string& s) {
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\', out += ch;
    else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", ch);
      out += buf;
    } else out += ch;
  }
}
}  // namespace

std::string TraceRecorder::Json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out = "{\"displayTimeUnit\":\"ms\",\"traceEvents\":[\n";
  bool first = true;
  char buf[160];
  for (const auto& b : buffers_) {
    std::snprintf(buf, sizeof buf, "%s{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":1,\"tid\":%d,\"args\":{\"name\":\"thread %d\"}}",
                  first ? "" : ",\n", b->tid, b->tid);
    out += buf;
    first = false;
    for (const Span& s : b->spans) {
      out += ",\n{\"name\":\"";
      AppendEscaped(out, s.name);
      std::snprintf(buf, sizeof buf, "\",\"cat\":\"%s\",\"ph\":\"X\",\"ts\":%.3f,\"dur\":%.3f,\"pid\":1,\"tid\":%d}", s.category,
                    s.beginUs, std::max(0.0, s.durUs), b->tid);
      out += buf;
    }
  }
  out += "\n]}\n";
  return out;
}

void TraceRecorder::WriteJson(const std::string& path) const {
  WriteTextFile(path, Json());
}

}  // namespace gloam
