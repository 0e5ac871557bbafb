# Benchmarks print figures; they are not part of the test suite (README names the commands).
add_executable(hmr_bid_benchmark bid_benchmark.cpp)
target_link_libraries(hmr_bid_benchmark PRIVATE hmr::common)
hmr_warnings(hmr_bid_benchmark)
