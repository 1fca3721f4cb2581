# libFuzzer target (clang only): cmake --preset fuzz && cmake --build --preset fuzz
add_executable(cyphal_decode_fuzz cyphal_decode_fuzz.cpp)
target_link_libraries(cyphal_decode_fuzz PRIVATE apace::cyphal)
target_compile_options(cyphal_decode_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(cyphal_decode_fuzz PRIVATE -fsanitize=fuzzer)
apace_warnings(cyphal_decode_fuzz)
