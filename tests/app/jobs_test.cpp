#include "jobs.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "drain.h"

namespace meshreel::app {
namespace {

using namespace std::chrono_literals;

using test::drain;

Asset named(const std::string& name) {
  Asset a;
  a.name = name;
  a.data = std::make_shared<const Mesh>();
  return a;
}

TEST(Jobs, RunsOnAWorkerAndAppliesOnlyInPoll) {
  Jobs jobs;
  Workspace ws;
  std::atomic<bool> ran{false};
  const auto ui_thread = std::this_thread::get_id();
  std::thread::id worker_thread;
  jobs.submit("make", [&](const ProgressFn& progress) {
    worker_thread = std::this_thread::get_id();
    report(progress, 0.5, "half");
    ran = true;
    JobOutput out;
    out.summary = "made one";
    out.apply = [](Workspace& w) { w.add(named("made")); };
    return out;
  });
  while (!ran) std::this_thread::sleep_for(1ms);
  std::this_thread::sleep_for(20ms);
  EXPECT_TRUE(ws.empty()) << "the worker must not touch the workspace";
  const auto reports = drain(jobs, ws);
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0].state, JobState::Done);
  EXPECT_EQ(reports[0].message, "made one");
  ASSERT_EQ(ws.assets().size(), 1u);
  EXPECT_EQ(ws.assets()[0].name, "made");
  EXPECT_NE(worker_thread, ui_thread);
}

TEST(Jobs, ReportsProgressWhileRunning) {
  Jobs jobs;
  Workspace ws;
  std::atomic<bool> reported{false}, release{false};
  jobs.submit("slow", [&](const ProgressFn& progress) {
    report(progress, 0.25, "stage one");
    reported = true;
    while (!release) std::this_thread::sleep_for(1ms);
    return JobOutput{};
  });
  while (!reported) std::this_thread::sleep_for(1ms);
  const auto active = jobs.active();
  ASSERT_EQ(active.size(), 1u);
  EXPECT_EQ(active[0].name, "slow");
  EXPECT_EQ(active[0].state, JobState::Running);
  EXPECT_DOUBLE_EQ(active[0].fraction, 0.25);
  EXPECT_EQ(active[0].stage, "stage one");
  EXPECT_FALSE(jobs.idle());
  release = true;
  drain(jobs, ws);
  EXPECT_TRUE(jobs.idle());
}

TEST(Jobs, CancelReachesTheJobAndDiscardsItsResult) {
  Jobs jobs;
  Workspace ws;
  std::atomic<bool> started{false}, saw_cancel{false};
  const uint64_t id = jobs.submit("long", [&](const ProgressFn& progress) {
    started = true;
    for (int i = 0; i < 100000; ++i) {
      if (!report(progress, i / 100000.0, "looping")) {
        saw_cancel = true;
        break;
      }
      std::this_thread::sleep_for(100us);
    }
    JobOutput out;
    out.apply = [](Workspace& w) { w.add(named("should not appear")); };
    return out;
  });
  // Queued behind it: cancelled before it starts, so it must never run.
  std::atomic<bool> second_ran{false};
  const uint64_t queued = jobs.submit("queued", [&](const ProgressFn&) {
    second_ran = true;
    return JobOutput{};
  });
  while (!started) std::this_thread::sleep_for(1ms);
  jobs.cancel(queued);
  jobs.cancel(id);
  const auto reports = drain(jobs, ws);
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[0].state, JobState::Cancelled);
  EXPECT_EQ(reports[1].state, JobState::Cancelled);
  EXPECT_TRUE(saw_cancel);
  EXPECT_FALSE(second_ran);
  EXPECT_TRUE(ws.empty());
}

TEST(Jobs, ErrorsAndExceptionsBecomeFailedReports) {
  Jobs jobs;
  Workspace ws;
  jobs.submit("bad file", [](const ProgressFn&) { return JobOutput{{}, Error{"x.obj: line 3: bad vertex"}, {}}; });
  jobs.submit("throws", [](const ProgressFn&) -> JobOutput { throw std::runtime_error("boom"); });
  const auto reports = drain(jobs, ws);
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[0].state, JobState::Failed);
  EXPECT_EQ(reports[0].message, "x.obj: line 3: bad vertex");
  EXPECT_EQ(reports[1].state, JobState::Failed);
  EXPECT_NE(reports[1].message.find("boom"), std::string::npos);
}

TEST(Jobs, DestructorCancelsWhatIsLeft) {
  std::atomic<bool> saw_cancel{false}, started{false};
  {
    Jobs jobs;
    jobs.submit("forever", [&](const ProgressFn& progress) {
      started = true;
      while (report(progress, 0.0, "spinning")) std::this_thread::sleep_for(1ms);
      saw_cancel = true;
      return JobOutput{};
    });
    while (!started) std::this_thread::sleep_for(1ms);
  }
  EXPECT_TRUE(saw_cancel);
}

}  // namespace
}  // namespace meshreel::app
