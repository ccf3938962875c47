// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/progress.h"

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

namespace xmpvo {

namespace {

std::atomic<bool> g_interrupted{false};
struct sigaction g_old_int, g_old_term;

extern "C" void OnInterrupt(int) {
  g_interrupted.store(true);
  // Async-signal-safe only: write(2) and sigaction(2). The next signal kills as usual.
  const char msg[] =
      "\nxmpvo: interrupted: finishing the frames in flight, then writing the manifest "
      "(interrupt again to stop at once)\n";
  ssize_t ignored = write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)ignored;
  struct sigaction dfl;
  std::memset(&dfl, 0, sizeof dfl);
  dfl.sa_handler = SIG_DFL;
  sigaction(SIGINT, &dfl, nullptr);
  sigaction(SIGTERM, &dfl, nullptr);
}

}  // namespace

static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

InterruptGuard::InterruptGuard() {
  g_interrupted.store(false);
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

bool InterruptGuard::Requested() { return g_interrupted.load(); }

std::string FormatSeconds(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%d min %02d s", int(s) / 60, int(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%d h %02d min", int(s) / 3600, int(s) / 60 % 60);
  return buf;
}

Progress::Progress(uint32_t total, FILE* out, bool tty, bool quiet)
    : total_(total), out_(out), tty_(tty), quiet_(quiet) {}

void Progress::FrameFinished(bool ok, uint64_t violating_rays, const std::string& line) {
  done_.fetch_add(1);
  if (!ok) failed_.fetch_add(1);
  if (violating_rays) violating_rays_.fetch_add(violating_rays);
  if (quiet_ && ok) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (tty_ && !quiet_) {
    if (!ok) {
      std::fprintf(out_, "\r\033[K%s\n", line.c_str());
      bar_drawn_ = false;
    }
    DrawLocked();
  } else {
    const uint32_t done = done_.load();
    const double s = elapsed_s();
    std::fprintf(out_, "[%u/%u %.2f frames/s] %s\n", done, total_, s > 0 ? done / s : 0.0,
                 line.c_str());
  }
  std::fflush(out_);
}

void Progress::DrawLocked() {
  const uint32_t done = done_.load();
  const double s = elapsed_s();
  const double fps = s > 0 ? done / s : 0;
  const double left = fps > 0 ? (total_ - done) / fps : -1;
  constexpr int kWidth = 30;
  const int filled = total_ ? int(double(kWidth) * done / total_) : kWidth;
  std::string bar(size_t(filled), '#');
  bar += std::string(size_t(kWidth - filled), '.');
  std::fprintf(out_, "\r\033[K[%s] %u/%u frames  %.2f frames/s  %s left  %llu violating rays%s",
               bar.c_str(), done, total_, fps, done ? FormatSeconds(left).c_str() : "?",
               static_cast<unsigned long long>(violating_rays_.load()),
               failed_.load() ? ("  " + std::to_string(failed_.load()) + " failed").c_str() : "");
  bar_drawn_ = true;
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (bar_drawn_) {
    std::fprintf(out_, "\n");
    bar_drawn_ = false;
  }
  std::fflush(out_);
}

}  // namespace xmpvo
