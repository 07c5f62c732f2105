#include "twinrig/perception/file_writer.hpp"

namespace twinrig::perception {

FileWriter::FileWriter(bool background, std::size_t max_waiting_bytes)
    : background_(background), max_bytes_(max_waiting_bytes) {
  if (background_) worker_ = std::thread([this] { work(); });
}

FileWriter::~FileWriter() {
  if (!background_) return;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

void FileWriter::rethrow_failure() {
  if (failure_) std::rethrow_exception(failure_);
}

void FileWriter::give(std::function<void()> job, std::size_t bytes) {
  if (!background_) {
    rethrow_failure();
    try {
      job();
    } catch (...) {
      failure_ = std::current_exception();
      throw;
    }
    return;
  }
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return failure_ || jobs_.empty() || waiting_bytes_ + bytes <= max_bytes_; });
  rethrow_failure();
  jobs_.push_back({std::move(job), bytes});
  waiting_bytes_ += bytes;
  lock.unlock();
  changed_.notify_all();
}

void FileWriter::drain() {
  if (!background_) return rethrow_failure();
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return jobs_.empty() && !running_; });
  rethrow_failure();
}

void FileWriter::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
    if (jobs_.empty()) return;  // stopping, nothing left
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    running_ = true;
    lock.unlock();
    std::exception_ptr error;
    try {
      job.run();
    } catch (...) {
      error = std::current_exception();
    }
    job.run = nullptr;  // the job's data goes before its bytes leave the count
    lock.lock();
    running_ = false;
    waiting_bytes_ -= job.bytes;
    if (error && !failure_) failure_ = error;
    if (failure_) {  // the jobs after a failure are dropped
      for (const Job& dropped : jobs_) waiting_bytes_ -= dropped.bytes;
      jobs_.clear();
    }
    changed_.notify_all();
  }
}

}  // namespace twinrig::perception
