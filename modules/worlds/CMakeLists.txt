apace_library(worlds SOURCES src/world_generator.cpp src/family_parts.cpp src/open_families.cpp src/walled_families.cpp
  DEPS apace::scenario apace::frontend apace::map apace::core)
