// HeartbeatSender (grpc_cell_port.h): Robot.Heartbeat fed from its own thread.
#include <chrono>

#include "cell/robot/v1/robot.grpc.pb.h"
#include "services/common/grpc/client.h"
#include "services/supervisor/grpc/grpc_cell_port.h"

namespace cell::supervisor {

namespace rpb = ::cell::robot::v1;

HeartbeatSender::HeartbeatSender(HeartbeatOptions options) : options_(std::move(options)) {}

HeartbeatSender::~HeartbeatSender() { Stop(); }

void HeartbeatSender::Start() {
  std::lock_guard<std::mutex> lock(mu_);
  if (thread_.joinable()) return;
  stopping_ = false;
  finished_ = false;
  last_error_.clear();
  acknowledged_ = 0;
  thread_ = std::thread([this] { Run(); });
}

void HeartbeatSender::Stop() {
  std::unique_lock<std::mutex> lock(mu_);
  if (!thread_.joinable()) return;
  stopping_ = true;
  cv_.notify_all();
  // A robot that does not answer must not keep Stop() waiting: cancel the stream after 1 s.
  if (!cv_.wait_for(lock, std::chrono::seconds(1), [this] { return finished_; }) &&
      context_ != nullptr) {
    context_->TryCancel();
  }
  lock.unlock();
  thread_.join();
}

bool HeartbeatSender::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return thread_.joinable() && !stopping_;
}

uint64_t HeartbeatSender::acknowledged() const { return acknowledged_.load(); }

std::string HeartbeatSender::last_error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_error_;
}

void HeartbeatSender::Run() {
  auto stub = rpb::Robot::NewStub(common::MakeChannel(options_.robot_address));
  uint64_t sequence = 0;
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    grpc::ClientContext context;
    context_ = &context;
    lock.unlock();
    auto stream = stub->Heartbeat(&context);
    rpb::HeartbeatRequest request;
    request.set_client_id(options_.client_id);
    rpb::HeartbeatResponse response;
    bool broken = false;
    lock.lock();
    while (!stopping_) {
      lock.unlock();
      request.set_sequence(++sequence);
      broken = !stream->Write(request) || !stream->Read(&response);
      lock.lock();
      if (broken) break;
      ++acknowledged_;
      last_error_.clear();
      cv_.wait_for(lock, options_.period, [this] { return stopping_; });
    }
    lock.unlock();
    if (!broken) {
      // Graceful end: disarm first, so closing the stream causes no retreat.
      request.set_sequence(++sequence);
      request.set_disarm(true);
      if (stream->Write(request)) (void)stream->Read(&response);
      stream->WritesDone();
    }
    const grpc::Status status = stream->Finish();
    lock.lock();
    context_ = nullptr;
    cv_.notify_all();
    if (stopping_) break;
    last_error_ = status.ok() ? "heartbeat stream ended" : status.error_message();
    cv_.wait_for(lock, options_.reconnect_period, [this] { return stopping_; });
  }
  finished_ = true;
  cv_.notify_all();
}

}  // namespace cell::supervisor
