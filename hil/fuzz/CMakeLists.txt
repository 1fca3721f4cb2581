# libFuzzer target (clang only): cmake --preset fuzz && cmake --build --preset fuzz
add_executable(mcap_reader_fuzz mcap_reader_fuzz.cpp)
target_link_libraries(mcap_reader_fuzz PRIVATE apace::mcap)
target_compile_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer)
apace_warnings(mcap_reader_fuzz)
