#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "twinrig/perception/file_writer.hpp"

using twinrig::perception::FileWriter;

TEST(FileWriter, JobsRunInTheOrderGivenOffTheCallersThread) {
  std::vector<int> order;
  std::thread::id ran_on;
  {
    FileWriter writer;
    for (int i = 0; i < 200; ++i)
      writer.give([&order, &ran_on, i] { order.push_back(i), ran_on = std::this_thread::get_id(); }, 10);
    writer.drain();
    ASSERT_EQ(order.size(), 200u);
    EXPECT_NE(ran_on, std::this_thread::get_id());
  }
  for (int i = 0; i < 200; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(FileWriter, TheJobsWaitingHoldNoMoreThanTheBound) {
  std::atomic<long> held{0}, most{0};
  FileWriter writer(true, 100);
  for (int i = 0; i < 50; ++i) {
    const long now = held += 30;
    most = std::max(most.load(), now);
    writer.give(
        [&held] {
          std::this_thread::sleep_for(std::chrono::microseconds(200));
          held -= 30;
        },
        30);
  }
  writer.drain();
  EXPECT_EQ(held, 0);
  // give() returned only with room for its job: at most three of 30 bytes waiting or running, and the
  // one being given.
  EXPECT_LE(most, 4 * 30);
  // A job larger than the bound still runs (alone).
  bool big = false;
  writer.give([&big] { big = true; }, 1000);
  writer.drain();
  EXPECT_TRUE(big);
}

TEST(FileWriter, TheFirstFailureStopsTheWriterAndIsThrownOnce) {
  for (bool background : {false, true}) {
    SCOPED_TRACE(background ? "background" : "inline");
    FileWriter writer(background);
    std::vector<int> ran;
    bool thrown = false;
    try {
      for (int i = 0; i < 100; ++i)
        writer.give(
            [&ran, i] {
              if (i == 3) throw std::runtime_error("frame 3: disk full");
              if (i == 7) throw std::runtime_error("frame 7: a second failure");
              ran.push_back(i);
            },
            1);
      writer.drain();
    } catch (const std::runtime_error& e) {
      thrown = true;
      EXPECT_STREQ(e.what(), "frame 3: disk full");
    }
    EXPECT_TRUE(thrown);
    EXPECT_EQ(ran, (std::vector<int>{0, 1, 2}));  // nothing after the failure
    EXPECT_THROW(writer.drain(), std::runtime_error);
    EXPECT_THROW(writer.give([] {}, 1), std::runtime_error);
  }
}
