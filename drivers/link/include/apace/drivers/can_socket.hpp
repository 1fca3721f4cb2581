#pragma once
// Non-blocking CAN FD frame I/O on one interface:
//  - "unix:PATH": a SOCK_SEQPACKET connection to an `apace-can bus unix:PATH` hub, one
//    `struct canfd_frame` (72 bytes, Linux layout) per record (the virtual bus);
//  - any other name: a SocketCAN PF_CAN/CAN_RAW socket with CAN_RAW_FD_FRAMES, error frames
//    enabled (CAN_RAW_ERR_FILTER) and kernel receive timestamps (SO_TIMESTAMP).
// Both paths share the record handling: error frames (CAN_ERR_FLAG) become kBusError or
// kBusOff events. open() may allocate (error text); send() and receive() never allocate, block
// or throw and return errno in the result.
#include <cstdint>
#include <string>

#include "apace/core/error.hpp"
#include "apace/cyphal/can_frame.hpp"

namespace apace::drivers {

enum class IoKind : std::uint8_t {
  kOk = 0,       // frame sent / received
  kWouldBlock,   // nothing to read, or the send queue is full (frame not sent)
  kBusError,     // an error frame was received (controller or protocol error)
  kBusOff,       // the controller went bus-off
  kIgnored,      // a record that is not a frame for us (RTR, unsupported size)
  kClosed,       // the peer (virtual bus hub) closed the connection
  kError,        // a system call failed: see err
};
const char* io_kind_name(IoKind k) noexcept;

struct IoResult {
  IoKind kind = IoKind::kOk;
  int err = 0;  // errno for kError
};

class CanSocket {
 public:
  CanSocket() = default;
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;
  CanSocket(CanSocket&& o) noexcept;
  CanSocket& operator=(CanSocket&& o) noexcept;
  ~CanSocket();

  // Opens the interface (see above). Error text names the missing kernel feature when the
  // kernel has no CAN support.
  static Result<CanSocket> open(const std::string& iface);

  IoResult send(const cyphal::CanFrame& frame) noexcept;
  // Receives one record; frame->timestamp_us is the kernel receive time (CLOCK_REALTIME, us),
  // or the current CLOCK_REALTIME when the kernel gave none.
  IoResult receive(cyphal::CanFrame* frame) noexcept;
  int fd() const noexcept { return fd_; }
  bool is_open() const noexcept { return fd_ >= 0; }
  bool is_virtual() const noexcept { return virtual_; }

 private:
  int fd_ = -1;
  bool virtual_ = false;
};

// Classifies an error frame's CAN ID and data (linux/can/error.h): kBusOff or kBusError.
IoKind classify_error_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t len) noexcept;

// Helpers shared with the hub (apace-can bus): Linux canfd_frame records.
inline constexpr int kRecordSize = 72;
void frame_to_record(const cyphal::CanFrame& f, std::uint8_t* rec) noexcept;
// fdf_marks_fd: the record is a virtual-bus record (CANFD_FDF tells FD from classic).
IoKind record_to_frame(const std::uint8_t* rec, long size, bool fdf_marks_fd, cyphal::CanFrame* f) noexcept;

// "strerror" text for errno values, never allocating (static strings).
const char* errno_text(int err) noexcept;

}  // namespace apace::drivers
