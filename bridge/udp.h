#pragma once
// A UDP socket (IPv4) for the bridge: bind, connect, send, and a receive with a deadline (ppoll, nanosecond
// resolution) on the steady clock. POSIX only.

#include <netinet/in.h>

#include <cstdint>
#include <string>

#include "bridge/protocol.h"

namespace mcv::bridge {

// Seconds on the steady clock (CLOCK_MONOTONIC).
double now();

// An IPv4 address and port. parse: a dotted quad or "localhost"; throws InputError naming `what` otherwise.
struct Endpoint {
  sockaddr_in addr{};
  static Endpoint parse(const std::string& host, int port, const std::string& what);
  std::string to_string() const;  // "127.0.0.1:5005"
};

// SCHED_FIFO at `priority` (1..99) for the calling thread while in scope, the previous policy restored after;
// priority 0: nothing changes. Real-time loops are mostly asleep (one tick's work per period), so this only makes
// them wake on time on a busy machine; the kernel's RT throttling still reserves 5 % for everything else.
// ok() is false (with why()) when the OS refused (no privilege): the loop then runs at ordinary priority.
class RealtimeScope {
 public:
  explicit RealtimeScope(int priority);
  ~RealtimeScope();
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;
  bool ok() const { return error_.empty(); }
  const std::string& why() const { return error_; }

 private:
  bool changed_ = false;
  int old_policy_ = 0;
  int old_priority_ = 0;
  std::string error_;
};

class UdpSocket {
 public:
  UdpSocket();  // throws ServiceError when no socket can be created
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Throws ServiceError with the OS's reason (address in use, ...).
  void bind(const Endpoint& local);
  // Fixes the peer: sends go there and only its datagrams are received; an ICMP "port unreachable" then shows
  // as ECONNREFUSED (recv returns -2).
  void connect(const Endpoint& peer);
  int local_port() const;

  // Sends a datagram (to `to`, or to the connected peer). Returns false when the OS refused it (the caller
  // counts it as lost: UDP promises nothing).
  bool send(const Bytes& b, const sockaddr_in* to = nullptr);
  // Waits until a datagram arrives or `deadline` (now() clock) passes. Returns its size (into buf, at most
  // kMaxDatagramBytes), 0 at the deadline, -2 for ECONNREFUSED. `from` receives the sender when non-null.
  int receive(std::uint8_t* buf, double deadline, sockaddr_in* from = nullptr);

 private:
  int fd_ = -1;
};

}  // namespace mcv::bridge
