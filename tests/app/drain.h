// Polls the job queue like the UI thread does, until every job has ended, and returns the reports. Tests wait
// on the jobs' completion, never on a time: the deadline only turns a hang into a failure, and is far past
// anything a loaded or sanitized machine needs (it returns as soon as the queue is idle).
#pragma once

#include <chrono>
#include <thread>
#include <vector>

#include "jobs.h"
#include "workspace.h"

namespace meshreel::app::test {

inline std::vector<JobReport> drain(Jobs& jobs, Workspace& ws) {
  using namespace std::chrono_literals;
  std::vector<JobReport> all;
  const auto hang_guard = std::chrono::steady_clock::now() + 240s;
  while (!jobs.idle() && std::chrono::steady_clock::now() < hang_guard) {
    for (auto& r : jobs.poll(ws)) all.push_back(std::move(r));
    std::this_thread::sleep_for(1ms);
  }
  for (auto& r : jobs.poll(ws)) all.push_back(std::move(r));
  return all;
}

}  // namespace meshreel::app::test
