#include "services/supervisor/grpc/test/service_processes.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "nlohmann/json.hpp"

namespace cell::supervisor::testing {
namespace {

namespace fs = std::filesystem;

fs::path SelfDir() {
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec).parent_path();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string SourceDir() {
  if (const char* dir = std::getenv("CELL_SOURCE_DIR"); dir != nullptr && *dir != '\0') return dir;
  for (fs::path p = SelfDir(); !p.empty() && p != p.root_path(); p = p.parent_path()) {
    if (fs::exists(p / "config" / "robot-sim.yaml")) return p.string();
  }
  return ".";
}

std::string BinDir() {
  if (const char* dir = std::getenv("CELL_BIN_DIR"); dir != nullptr && *dir != '\0') return dir;
  return (SelfDir().parent_path() / "bin").string();  // build/tests/<test> -> build/bin
}

absl::StatusOr<std::unique_ptr<ServiceProcess>> ServiceProcess::Start(
    const std::string& binary, const std::string& config, const std::vector<std::string>& args,
    const std::string& log_dir, double timeout_s, int grpc_port) {
  const std::string exe = BinDir() + "/" + binary;
  if (access(exe.c_str(), X_OK) != 0) {
    return absl::NotFoundError(absl::StrCat(exe, " is not an executable (build it first)"));
  }
  std::unique_ptr<ServiceProcess> p(new ServiceProcess());
  p->log_path_ = absl::StrCat(log_dir, "/", binary, ".log");
  const std::string ready = absl::StrCat(log_dir, "/", binary, ".ready.json");
  std::error_code ec;
  fs::remove(ready, ec);
  std::vector<std::string> argv = {exe,
                                   "--config",
                                   SourceDir() + "/config/" + config,
                                   "--grpc-address",
                                   absl::StrCat("127.0.0.1:", grpc_port),
                                   "--metrics-address",
                                   "127.0.0.1:0",
                                   "--ready-file",
                                   ready};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid < 0) return absl::InternalError("fork failed");
  if (pid == 0) {
    const int fd = open(p->log_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    std::vector<char*> c;
    for (std::string& a : argv) c.push_back(a.data());
    c.push_back(nullptr);
    execv(exe.c_str(), c.data());
    _exit(127);
  }
  p->pid_ = pid;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(timeout_s * 1e3));
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      p->pid_ = -1;
      return absl::UnavailableError(absl::StrCat(binary, " exited (status ", status,
                                                 ") before it was ready:\n", p->LogTail()));
    }
    if (fs::exists(ready, ec)) {
      try {
        const nlohmann::json j = nlohmann::json::parse(ReadFile(ready));
        p->port_ = j.at("grpc_port").get<int>();
        if (p->port_ > 0) return p;
      } catch (const std::exception&) {
        // not complete yet
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return absl::DeadlineExceededError(
      absl::StrCat(binary, " not ready after ", timeout_s, " s:\n", p->LogTail()));
}

void ServiceProcess::Kill() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

ServiceProcess::~ServiceProcess() {
  if (pid_ <= 0) return;
  kill(pid_, SIGTERM);
  for (int i = 0; i < 100; ++i) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
}

std::string ServiceProcess::LogTail(size_t bytes) const {
  const std::string log = ReadFile(log_path_);
  return log.size() <= bytes ? log : log.substr(log.size() - bytes);
}

int ClosedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t n = sizeof(a);
  int port = 1;
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) == 0) {
    port = ntohs(a.sin_port);
  }
  close(fd);
  return port;
}

}  // namespace cell::supervisor::testing
