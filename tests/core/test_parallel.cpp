// core/parallel.hpp: every item runs once, and a failure is reported as the smallest failing
// item's, whatever the worker count.
#include <catch2/catch.hpp>

#include <stdexcept>
#include <string>
#include <vector>

#include "core/parallel.hpp"

using namespace nefem;

TEST_CASE("parallel_for runs every item once, on any worker count", "[core][parallel]") {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<int> runs(1000, 0);
    parallel_for(runs.size(), threads, [&](std::size_t i) { runs[i] += int(i % 7) + 1; });
    for (std::size_t i = 0; i < runs.size(); ++i) REQUIRE(runs[i] == int(i % 7) + 1);
  }
  int calls = 0;
  parallel_for(0, 4, [&](std::size_t) { ++calls; });
  CHECK(calls == 0);
  CHECK(worker_count(0, 10) >= 1);
  CHECK(worker_count(5, 2) == 2);
  CHECK(worker_count(-3, 10) >= 1);
}

TEST_CASE("parallel_for rethrows the smallest failing item's exception", "[core][parallel]") {
  for (int threads : {1, 2, 4})
    for (int repeat = 0; repeat < 20; ++repeat) {
      std::vector<char> ran(400, 0);
      try {
        parallel_for(ran.size(), threads, [&](std::size_t i) {
          ran[i] = 1;
          if (i == 123 || i == 124 || i == 390) throw std::runtime_error(std::to_string(i));
        });
        FAIL("no exception");
      } catch (const std::runtime_error& e) {
        CHECK(std::string(e.what()) == "123");
      }
      for (std::size_t i = 0; i <= 123; ++i) REQUIRE(ran[i] == 1);  // every item below it ran
    }
}
