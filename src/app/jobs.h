// Long operations off the UI thread. A job is a function that gets its inputs by value (copies or
// shared_ptr<const>), runs on the worker, reports progress through a meshreel::ProgressFn (whose false
// return is how cancellation reaches it), and returns an `apply` step. The UI thread calls poll() once per
// frame: finished jobs' apply steps run there, against the Workspace, so only the UI thread mutates it.
//
// One worker, jobs in submission order: on a laptop a second file read in parallel mostly competes for the
// same disk and cores, and ordered completion keeps the log readable.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "meshreel/progress.h"
#include "meshreel/status.h"
#include "workspace.h"

namespace meshreel::app {

// What a finished job hands back to the UI thread. `apply` runs there; an error skips it.
struct JobOutput {
  std::function<void(Workspace&)> apply;
  std::optional<Error> error;
  std::string summary;  // for the log, e.g. "26719 vertices in 0.41 s"
  // Set by a job whose work so far is worth keeping when it is cancelled (a tracked take: the frames done
  // stay): its apply still runs after a cancel; the report says Cancelled with the summary.
  bool keep_when_cancelled = false;
};

using JobFn = std::function<JobOutput(const ProgressFn& progress)>;

enum class JobState { Queued, Running, Done, Failed, Cancelled };
const char* job_state_name(JobState state);

// A snapshot for the progress bar.
struct JobStatus {
  uint64_t id = 0;
  std::string name;
  JobState state = JobState::Queued;
  double fraction = 0.0;
  std::string stage;
};

// Returned by poll() for each job that ended since the last poll, after its apply step ran.
struct JobReport {
  uint64_t id = 0;
  std::string name;
  JobState state = JobState::Done;  // Done, Failed or Cancelled
  std::string message;              // the error, or the job's summary
  double seconds = 0.0;
};

class Jobs {
 public:
  Jobs();
  ~Jobs();  // cancels what is left and joins the worker
  Jobs(const Jobs&) = delete;
  Jobs& operator=(const Jobs&) = delete;

  uint64_t submit(std::string name, JobFn fn);
  // Asks a queued or running job to stop: a queued one never starts; a running one sees its ProgressFn return
  // false, and whatever it returns afterwards is discarded.
  void cancel(uint64_t id);
  void cancel_all();

  // UI thread only: applies finished jobs' results to `workspace`, in submission order.
  std::vector<JobReport> poll(Workspace& workspace);

  // Queued and running jobs, oldest first.
  std::vector<JobStatus> active() const;
  // True when nothing is queued, running or waiting to be applied.
  bool idle() const;

 private:
  struct Job;
  void worker_loop();

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Job>> queue_;     // queued and running
  std::vector<std::shared_ptr<Job>> finished_; // waiting for poll()
  uint64_t next_id_ = 1;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace meshreel::app
