apace_library(cyphal SOURCES src/crc.cpp src/can_id.cpp src/transfer.cpp src/reassembler.cpp
  src/messages.cpp src/candump.cpp DEPS apace::core)
