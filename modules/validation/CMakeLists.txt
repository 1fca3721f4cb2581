apace_library(validation SOURCES src/exact_validation.cpp DEPS apace::planner apace::scenario apace::core)
