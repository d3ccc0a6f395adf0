#include "jobs.h"

#include <atomic>
#include <chrono>
#include <exception>

namespace meshreel::app {

const char* job_state_name(JobState state) {
  switch (state) {
    case JobState::Queued: return "queued";
    case JobState::Running: return "running";
    case JobState::Done: return "done";
    case JobState::Failed: return "failed";
    case JobState::Cancelled: return "cancelled";
  }
  return "?";
}

struct Jobs::Job {
  uint64_t id = 0;
  std::string name;
  JobFn fn;
  std::atomic<bool> cancel_requested{false};
  // Guarded by Jobs::mutex_.
  JobState state = JobState::Queued;
  double fraction = 0.0;
  std::string stage;
  JobOutput output;
  double seconds = 0.0;
};

Jobs::Jobs() : worker_([this] { worker_loop(); }) {}

Jobs::~Jobs() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& job : queue_) job->cancel_requested = true;
  }
  wake_.notify_all();
  worker_.join();
}

uint64_t Jobs::submit(std::string name, JobFn fn) {
  auto job = std::make_shared<Job>();
  {
    std::lock_guard lock(mutex_);
    job->id = next_id_++;
    job->name = std::move(name);
    job->fn = std::move(fn);
    queue_.push_back(job);
  }
  wake_.notify_one();
  return job->id;
}

void Jobs::cancel(uint64_t id) {
  std::lock_guard lock(mutex_);
  for (auto& job : queue_) {
    if (job->id == id) job->cancel_requested = true;
  }
}

void Jobs::cancel_all() {
  std::lock_guard lock(mutex_);
  for (auto& job : queue_) job->cancel_requested = true;
}

void Jobs::worker_loop() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping with nothing left
      job = queue_.front();
      job->state = JobState::Running;
    }
    const auto start = std::chrono::steady_clock::now();
    JobOutput output;
    if (!job->cancel_requested) {
      ProgressFn progress = [this, raw = job.get()](double fraction, std::string_view stage) {
        std::lock_guard lock(mutex_);
        raw->fraction = fraction;
        raw->stage.assign(stage);
        return !raw->cancel_requested.load();
      };
      // A throwing job must not take the workbench down: it becomes a failed job with the message.
      try {
        output = job->fn(progress);
      } catch (const std::exception& e) {
        output = JobOutput{{}, Error{std::string("unexpected exception: ") + e.what()}, {}};
      } catch (...) {
        output = JobOutput{{}, Error{"unexpected exception"}, {}};
      }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    {
      std::lock_guard lock(mutex_);
      job->seconds = seconds;
      job->fn = nullptr;  // frees captured inputs now, not at poll()
      if (job->cancel_requested) {
        job->state = JobState::Cancelled;
      } else if (output.error) {
        job->state = JobState::Failed;
      } else {
        job->state = JobState::Done;
      }
      job->output = std::move(output);
      queue_.pop_front();
      finished_.push_back(job);
    }
  }
}

std::vector<JobReport> Jobs::poll(Workspace& workspace) {
  std::vector<std::shared_ptr<Job>> done;
  {
    std::lock_guard lock(mutex_);
    done.swap(finished_);
  }
  std::vector<JobReport> reports;
  for (auto& job : done) {
    JobReport r{job->id, job->name, job->state, {}, job->seconds};
    if (job->state == JobState::Done) {
      if (job->output.apply) job->output.apply(workspace);
      r.message = job->output.summary;
    } else if (job->state == JobState::Failed) {
      r.message = job->output.error->message;
    } else if (job->output.keep_when_cancelled && !job->output.error) {
      if (job->output.apply) job->output.apply(workspace);
      r.message = "cancelled; kept " + job->output.summary;
    } else {
      r.message = "cancelled";
    }
    reports.push_back(std::move(r));
  }
  return reports;
}

std::vector<JobStatus> Jobs::active() const {
  std::lock_guard lock(mutex_);
  std::vector<JobStatus> out;
  for (const auto& job : queue_) out.push_back({job->id, job->name, job->state, job->fraction, job->stage});
  return out;
}

bool Jobs::idle() const {
  std::lock_guard lock(mutex_);
  return queue_.empty() && finished_.empty();
}

}  // namespace meshreel::app
