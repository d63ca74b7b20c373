#include "test_servers.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace mcv::synth::testing {

std::string completion_body(const std::string& content) {
  return nlohmann::json{{"id", "chatcmpl-test"},
                        {"object", "chat.completion"},
                        {"choices",
                         {{{"index", 0},
                           {"message", {{"role", "assistant"}, {"content", content}}},
                           {"finish_reason", "stop"}}}},
                        {"usage", {{"prompt_tokens", 10}, {"completion_tokens", 5}, {"total_tokens", 15}}}}
      .dump();
}

std::string error_body(const std::string& message) {
  return nlohmann::json{{"error", {{"message", message}, {"type", "test"}}}}.dump();
}

ScriptedServer::ScriptedServer(std::vector<Reply> script) : script_(std::move(script)) {
  server_.Post("/v1/chat/completions", [this](const httplib::Request& req, httplib::Response& res) {
    const int index = count_.fetch_add(1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      received_.push_back(req);
      arrivals_.push_back(std::chrono::steady_clock::now());
    }
    if (index >= static_cast<int>(script_.size())) {
      res.status = 500;
      res.set_content(error_body("script exhausted"), "application/json");
      return;
    }
    const Reply& r = script_[static_cast<std::size_t>(index)];
    if (r.delay.count() > 0) std::this_thread::sleep_for(r.delay);
    res.status = r.status;
    for (const auto& [k, v] : r.headers) res.set_header(k.c_str(), v);
    res.set_content(r.body, "application/json");
  });
  port_ = server_.bind_to_any_port("127.0.0.1");
  if (port_ <= 0) throw std::runtime_error("ScriptedServer: cannot bind 127.0.0.1");
  thread_ = std::thread([this] { server_.listen_after_bind(); });
  // stop() before the accept loop runs would be lost (httplib 0.11 has no wait_until_ready): wait for it.
  while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

ScriptedServer::~ScriptedServer() {
  server_.stop();
  if (thread_.joinable()) thread_.join();
}

std::string ScriptedServer::base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

std::vector<httplib::Request> ScriptedServer::received() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return received_;
}

std::vector<std::chrono::steady_clock::time_point> ScriptedServer::arrivals() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return arrivals_;
}

namespace {

int loopback_listener(int* port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("socket() failed");
  int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 8) != 0) {
    ::close(fd);
    throw std::runtime_error("bind/listen on 127.0.0.1 failed");
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  *port = ntohs(addr.sin_port);
  return fd;
}

// Reads headers and a Content-Length body (the client's request) so that closing does not reset early.
void read_request(int fd) {
  std::string data;
  char buf[4096];
  std::size_t need = std::string::npos;
  while (true) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 2000) <= 0) return;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return;
    data.append(buf, static_cast<std::size_t>(n));
    const auto end = data.find("\r\n\r\n");
    if (end != std::string::npos && need == std::string::npos) {
      std::size_t length = 0;
      std::string lower = data.substr(0, end);
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      const auto cl = lower.find("content-length:");
      if (cl != std::string::npos) length = std::stoul(lower.substr(cl + 15));
      need = end + 4 + length;
    }
    if (need != std::string::npos && data.size() >= need) return;
  }
}

}  // namespace

RawServer::RawServer(std::vector<std::string> responses) : responses_(std::move(responses)) {
  listen_fd_ = loopback_listener(&port_);
  thread_ = std::thread([this] { serve(); });
}

void RawServer::serve() {
  while (!stop_.load()) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) continue;
    const int index = count_.fetch_add(1);
    read_request(fd);
    const std::string& r = index < static_cast<int>(responses_.size()) ? responses_[static_cast<std::size_t>(index)]
                                                                         : responses_.back();
    std::size_t sent = 0;
    while (sent < r.size()) {
      const ssize_t n = ::send(fd, r.data() + sent, r.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) break;
      sent += static_cast<std::size_t>(n);
    }
    ::shutdown(fd, SHUT_WR);
    ::close(fd);
  }
}

RawServer::~RawServer() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  ::close(listen_fd_);
}

std::string RawServer::base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

int unused_port() {
  int port = 0;
  const int fd = loopback_listener(&port);
  ::close(fd);
  return port;
}

}  // namespace mcv::synth::testing
