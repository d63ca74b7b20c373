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

std::string completion_body(const std::string& content, const std::string& finish_reason, const std::string& model,
                            const std::string& usage_json) {
  nlohmann::json j{{"id", "chatcmpl-test"},
                   {"object", "chat.completion"},
                   {"choices",
                    {{{"index", 0},
                      {"message", {{"role", "assistant"}, {"content", content}}},
                      {"finish_reason", finish_reason}}}},
                   {"usage", usage_json.empty()
                                 ? nlohmann::json{{"prompt_tokens", 10}, {"completion_tokens", 5}, {"total_tokens", 15}}
                                 : nlohmann::json::parse(usage_json)}};
  if (!model.empty()) j["model"] = model;
  return j.dump();
}

namespace {

Reply json_reply(int status, nlohmann::json body) { return Reply{status, body.dump(), {}, std::chrono::milliseconds(0)}; }

// OpenAI's 400 for a parameter a model does not support (the shape the API sends).
Reply openai_rejection(const std::string& param, const std::string& code, const std::string& message) {
  return json_reply(400, {{"error", {{"message", message}, {"type", "invalid_request_error"}, {"param", param},
                                     {"code", code}}}});
}

}  // namespace

Gate openai_reasoning_gate(const std::string& key) {
  return [key](const httplib::Request& req) -> std::optional<Reply> {
    if (req.get_header_value("Authorization") != "Bearer " + key)
      return json_reply(401, {{"error", {{"message", "Incorrect API key provided."}, {"type", "invalid_request_error"},
                                         {"param", nullptr}, {"code", "invalid_api_key"}}}});
    const auto body = nlohmann::json::parse(req.body);
    if (body.contains("temperature") && body["temperature"] != 1)
      return openai_rejection("temperature", "unsupported_value",
                              "Unsupported value: 'temperature' does not support " + body["temperature"].dump() +
                                  " with this model. Only the default (1) value is supported.");
    if (body.contains("max_tokens"))
      return openai_rejection("max_tokens", "unsupported_parameter",
                              "Unsupported parameter: 'max_tokens' is not supported with this model. Use "
                              "'max_completion_tokens' instead.");
    return std::nullopt;
  };
}

Gate azure_gate(const std::string& key, const std::string& api_version) {
  return [key, api_version](const httplib::Request& req) -> std::optional<Reply> {
    if (req.has_header("Authorization") || req.get_header_value("api-key") != key)
      return json_reply(401, {{"error", {{"code", "401"},
                                         {"message", "Access denied due to invalid subscription key or wrong API "
                                                     "endpoint. Make sure to provide a valid key for an active "
                                                     "subscription and use a correct regional API endpoint for your "
                                                     "resource."}}}});
    if (req.get_param_value("api-version") != api_version)
      return json_reply(404, {{"error", {{"code", "404"}, {"message", "Resource not found"}}}});
    return std::nullopt;
  };
}

Gate keyless_gate() {
  return [](const httplib::Request& req) -> std::optional<Reply> {
    if (req.has_header("Authorization") || req.has_header("api-key"))
      return json_reply(400, {{"error", {{"message", "test: this server was started without a key and got one"},
                                         {"type", "invalid_request_error"}}}});
    return std::nullopt;
  };
}

std::string error_body(const std::string& message) {
  return nlohmann::json{{"error", {{"message", message}, {"type", "test"}}}}.dump();
}

ScriptedServer::ScriptedServer(std::vector<Reply> script, Gate gate, const std::string& path)
    : script_(std::move(script)), gate_(std::move(gate)) {
  server_.Post(path, [this](const httplib::Request& req, httplib::Response& res) {
    count_.fetch_add(1);
    std::optional<Reply> gated = gate_ ? gate_(req) : std::nullopt;
    int index = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      received_.push_back(req);
      arrivals_.push_back(std::chrono::steady_clock::now());
      if (!gated) index = scripted_++;
    }
    if (!gated && index >= static_cast<int>(script_.size())) {
      res.status = 500;
      res.set_content(error_body("script exhausted"), "application/json");
      return;
    }
    const Reply& r = gated ? *gated : script_[static_cast<std::size_t>(index)];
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

std::string ScriptedServer::base_url() const { return root_url() + "/v1"; }
std::string ScriptedServer::root_url() const { return "http://127.0.0.1:" + std::to_string(port_); }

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
