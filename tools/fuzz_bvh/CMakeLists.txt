# libFuzzer target for the BVH reader (and the mapping behind it). Needs clang:
#   cmake -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
#         -DHULLCAP_BUILD_FUZZERS=ON && ninja -C build-fuzz fuzz_bvh
#   mkdir -p /tmp/bvh_corpus   # libFuzzer adds new inputs to the first folder; seeds from the second
#   build-fuzz/tools/fuzz_bvh/fuzz_bvh -max_total_time=120 -max_len=8192 /tmp/bvh_corpus tests/data/bvh
if(HULLCAP_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(WARNING "fuzz_bvh needs clang (libFuzzer); not built with ${CMAKE_CXX_COMPILER_ID}")
    return()
  endif()
  # The motion sources are compiled into the fuzzer itself so that libFuzzer's
  # coverage instrumentation sees them.
  set(_motion ${PROJECT_SOURCE_DIR}/runtime/motion)
  add_executable(fuzz_bvh fuzz_bvh.cpp ${_motion}/bvh.cpp ${_motion}/skeleton.cpp ${_motion}/motion.cpp)
  target_include_directories(fuzz_bvh PRIVATE ${PROJECT_SOURCE_DIR})
  # hullcap_warnings carries GCC-only flags; the same warnings, spelled for clang.
  target_compile_options(fuzz_bvh PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
                         -Wall -Wextra -Wpedantic -Wshadow)
  target_link_options(fuzz_bvh PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_bvh PRIVATE hullcap_core Eigen3::Eigen nlohmann_json::nlohmann_json
                        fmt::fmt)
endif()
