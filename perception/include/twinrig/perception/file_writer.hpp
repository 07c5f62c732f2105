#pragma once
// Files written off the calling thread: a recording encodes and writes its frames while the simulation
// goes on. Jobs run one at a time in the order they were given, so a job may rely on the files of the
// jobs before it (a hard link to a frame, an index line after its frame's files). The jobs waiting hold
// at most a set number of bytes: give() blocks while they would hold more, so memory stays bounded.
// The first job that throws stops the writer: the jobs after it are dropped, and that error is thrown
// by the next give() or drain(); the files written before it stay whole (each written atomically).
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace twinrig::perception {

class FileWriter {
 public:
  /// `background` false: each job runs inside give() (for callers that write a few files, and tests).
  explicit FileWriter(bool background = true, std::size_t max_waiting_bytes = std::size_t(256) << 20);
  /// Runs the jobs still waiting; an error there is lost: call drain() to see it.
  ~FileWriter();
  FileWriter(const FileWriter&) = delete;
  FileWriter& operator=(const FileWriter&) = delete;

  /// Queues `job`, which holds about `bytes` of data until it has run (a job larger than the bound runs
  /// alone). @throws the error of an earlier job, if one failed.
  void give(std::function<void()> job, std::size_t bytes);
  /// Waits until every job given has run. @throws the first job's error, if one failed.
  void drain();
  bool background() const { return background_; }

 private:
  struct Job {
    std::function<void()> run;
    std::size_t bytes;
  };
  void work();
  void rethrow_failure();  // with the lock held

  const bool background_;
  const std::size_t max_bytes_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Job> jobs_;
  std::size_t waiting_bytes_ = 0;
  bool running_ = false;  // the worker is inside a job
  bool stopping_ = false;
  std::exception_ptr failure_;
  std::thread worker_;
};

}  // namespace twinrig::perception
