#pragma once
// Real HTTP servers on 127.0.0.1 for the LLM client tests: a scripted cpp-httplib server, and a raw TCP server
// for replies httplib will not produce (a Content-Length larger than the body).

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>

namespace mcv::synth::testing {

// One scripted reply.
struct Reply {
  int status = 200;
  std::string body;
  std::map<std::string, std::string> headers;
  std::chrono::milliseconds delay{0};  // the handler sleeps this long before answering
};

// The body of a successful chat completion whose answer is `content`.
std::string completion_body(const std::string& content);

// An OpenAI-style error body {"error": {"message": ...}}.
std::string error_body(const std::string& message);

// Serves POST /v1/chat/completions from a script, one reply per request in order; after the script, 500
// "script exhausted". Records every request. Binds 127.0.0.1 on a free port.
class ScriptedServer {
 public:
  explicit ScriptedServer(std::vector<Reply> script);
  ~ScriptedServer();

  std::string base_url() const;  // http://127.0.0.1:PORT/v1
  int requests() const { return count_.load(); }
  std::vector<httplib::Request> received() const;
  // Times at which requests arrived (steady clock).
  std::vector<std::chrono::steady_clock::time_point> arrivals() const;

 private:
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
  std::vector<Reply> script_;
  std::atomic<int> count_{0};
  mutable std::mutex mutex_;
  std::vector<httplib::Request> received_;
  std::vector<std::chrono::steady_clock::time_point> arrivals_;
};

// A raw TCP server on 127.0.0.1: each accepted connection reads one request and gets the next scripted byte
// string verbatim, then the connection is closed.
class RawServer {
 public:
  explicit RawServer(std::vector<std::string> responses);
  ~RawServer();
  std::string base_url() const;
  int connections() const { return count_.load(); }

 private:
  void serve();
  int listen_fd_ = -1;
  int port_ = 0;
  std::vector<std::string> responses_;
  std::atomic<int> count_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A loopback port with nothing listening on it (bound, then closed).
int unused_port();

}  // namespace mcv::synth::testing
