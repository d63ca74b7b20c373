#include "bridge/udp.h"

#include <arpa/inet.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace mcv::bridge {

double now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Endpoint Endpoint::parse(const std::string& host, int port, const std::string& what) {
  Endpoint e;
  e.addr.sin_family = AF_INET;
  if (port < 0 || port > 65535) throw InputError(what + ": port " + std::to_string(port) + " outside 0..65535");
  e.addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const std::string h = host == "localhost" ? "127.0.0.1" : host;
  if (inet_pton(AF_INET, h.c_str(), &e.addr.sin_addr) != 1)
    throw InputError(what + ": host \"" + host + "\" is not an IPv4 address (e.g. 127.0.0.1) or localhost");
  return e;
}

std::string Endpoint::to_string() const {
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &addr.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(addr.sin_port));
}

RealtimeScope::RealtimeScope(int priority) {
  if (priority == 0) return;
  if (priority < 1 || priority > 99) throw InputError("real-time priority: expected 0 (off) or 1..99");
  sched_param old{};
  pthread_getschedparam(pthread_self(), &old_policy_, &old);
  old_priority_ = old.sched_priority;
  sched_param p{};
  p.sched_priority = priority;
  if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p); rc != 0) {
    error_ = std::string("SCHED_FIFO refused: ") + std::strerror(rc);
    return;
  }
  changed_ = true;
}

RealtimeScope::~RealtimeScope() {
  if (!changed_) return;
  sched_param p{};
  p.sched_priority = old_priority_;
  pthread_setschedparam(pthread_self(), old_policy_, &p);
}

UdpSocket::UdpSocket() : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0)) {
  if (fd_ < 0) throw ServiceError(std::string("cannot create a UDP socket: ") + std::strerror(errno));
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpSocket::bind(const Endpoint& local) {
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local.addr), sizeof local.addr) != 0)
    throw ServiceError("cannot bind UDP " + local.to_string() + ": " + std::strerror(errno));
}

void UdpSocket::connect(const Endpoint& peer) {
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer.addr), sizeof peer.addr) != 0)
    throw ServiceError("cannot reach " + peer.to_string() + ": " + std::strerror(errno));
}

int UdpSocket::local_port() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

bool UdpSocket::send(const Bytes& b, const sockaddr_in* to) {
  const ssize_t n = to ? ::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(to), sizeof *to)
                       : ::send(fd_, b.data(), b.size(), 0);
  return n == static_cast<ssize_t>(b.size());
}

int UdpSocket::receive(std::uint8_t* buf, double deadline, sockaddr_in* from) {
  for (;;) {
    sockaddr_in src{};
    socklen_t len = sizeof src;
    const ssize_t n = ::recvfrom(fd_, buf, kMaxDatagramBytes, 0, reinterpret_cast<sockaddr*>(&src), &len);
    if (n >= 0) {
      if (from) *from = src;
      if (n > 0) return static_cast<int>(n);
      continue;  // an empty datagram: not ours, ignore
    }
    if (errno == ECONNREFUSED) return -2;
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return 0;
    const double wait = deadline - now();
    if (wait <= 0.0) return 0;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(wait);
    ts.tv_nsec = static_cast<long>((wait - std::floor(wait)) * 1e9);
    pollfd p{fd_, POLLIN, 0};
    ::ppoll(&p, 1, &ts, nullptr);
  }
}

}  // namespace mcv::bridge
