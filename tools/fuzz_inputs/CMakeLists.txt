# libFuzzer target for rig.yaml, take.json, poses/truth lines and body files. Needs clang:
#   cmake -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
#         -DHULLCAP_BUILD_FUZZERS=ON -DHULLCAP_WITH_EGL=OFF && ninja -C build-fuzz fuzz_inputs
#   mkdir -p /tmp/inputs_corpus
#   build-fuzz/tools/fuzz_inputs/fuzz_inputs -max_total_time=120 -max_len=4096 \
#       /tmp/inputs_corpus tests/data/inputs
# (seed files in tests/data/inputs start with the selector byte: 0 rig, 1 take, 2 pose, 3 truth, 4 body)
if(HULLCAP_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(WARNING "fuzz_inputs needs clang (libFuzzer); not built with ${CMAKE_CXX_COMPILER_ID}")
    return()
  endif()
  # The parsers are compiled into the fuzzer itself so that libFuzzer's
  # coverage instrumentation sees them.
  add_executable(fuzz_inputs fuzz_inputs.cpp ${PROJECT_SOURCE_DIR}/runtime/geometry/camera.cpp
                 ${PROJECT_SOURCE_DIR}/runtime/take/take.cpp
                 ${PROJECT_SOURCE_DIR}/runtime/poses/poses_io.cpp
                 ${PROJECT_SOURCE_DIR}/actors/tracking/body_json.cpp)
  target_include_directories(fuzz_inputs PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(fuzz_inputs PRIVATE -fsanitize=fuzzer,address,undefined
                         -fno-omit-frame-pointer -Wall -Wextra -Wpedantic -Wshadow)
  target_link_options(fuzz_inputs PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_inputs PRIVATE hullcap_core Eigen3::Eigen nlohmann_json::nlohmann_json
                        fmt::fmt spdlog::spdlog opencv_core opencv_imgcodecs)
endif()
