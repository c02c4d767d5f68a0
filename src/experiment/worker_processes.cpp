#include "experiment/worker_processes.hpp"

#include "control/ipopt_lock.hpp"

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace safelane {

void RunInWorkers(const std::vector<int>& todo, int jobs, const std::function<std::string(int)>& run_item,
                  const std::function<void(nlohmann::json)>& on_record) {
  std::vector<int> fds;
  std::vector<pid_t> pids;
  std::fflush(nullptr);
  for (int w = 0; w < jobs; ++w) {
    int p[2];
    if (pipe(p) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {  // worker
      control_internal::ResetIpoptProcessMutexInForkedChild();
      close(p[0]);
      for (std::size_t k = static_cast<std::size_t>(w); k < todo.size(); k += static_cast<std::size_t>(jobs)) {
        const std::string line = run_item(todo[k]);
        for (std::size_t off = 0; off < line.size();) {
          const ssize_t n = write(p[1], line.data() + off, line.size() - off);
          if (n <= 0) _exit(3);
          off += static_cast<std::size_t>(n);
        }
      }
      close(p[1]);
      _exit(0);
    }
    close(p[1]);
    fds.push_back(p[0]);
    pids.push_back(pid);
  }
  std::vector<std::string> partial(fds.size());
  std::vector<bool> open(fds.size(), true);
  for (int alive = static_cast<int>(fds.size()); alive > 0;) {
    std::vector<pollfd> pfd;
    std::vector<std::size_t> which;
    for (std::size_t i = 0; i < fds.size(); ++i)
      if (open[i]) {
        pfd.push_back({fds[i], POLLIN, 0});
        which.push_back(i);
      }
    if (poll(pfd.data(), pfd.size(), -1) < 0 && errno != EINTR) throw std::runtime_error("poll failed");
    for (std::size_t k = 0; k < pfd.size(); ++k) {
      if (!(pfd[k].revents & (POLLIN | POLLHUP))) continue;
      char buf[65536];
      const ssize_t n = read(pfd[k].fd, buf, sizeof buf);
      const std::size_t i = which[k];
      if (n <= 0) {
        open[i] = false;
        close(fds[i]);
        --alive;
        continue;
      }
      partial[i].append(buf, static_cast<std::size_t>(n));
      for (std::size_t nl; (nl = partial[i].find('\n')) != std::string::npos;) {
        nlohmann::json j = nlohmann::json::parse(partial[i].substr(0, nl));
        partial[i].erase(0, nl + 1);
        on_record(std::move(j));
      }
    }
  }
  for (pid_t pid : pids) {
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
      throw std::runtime_error("a worker process failed (status " + std::to_string(status) + ")");
  }
}

}  // namespace safelane
