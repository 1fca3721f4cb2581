apace_library(worlds SOURCES src/world_generator.cpp src/family_parts.cpp src/open_families.cpp src/walled_families.cpp
  DEPS apace::planner apace::scenario apace::frontend apace::map apace::core)
# The same seed gives the same world on x86-64 and aarch64: no fused multiply-adds in the draws
# (GCC contracts a * b + c by default where the target has FMA).
target_compile_options(apace_worlds PRIVATE -ffp-contract=off)
