#include "scheduler/process_session.h"

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace scheduler {

namespace {

// Fields of /proc/PID/stat after the command (which may hold spaces and ')').
std::vector<std::string> statFields(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(in, text)) return {};
  const size_t close = text.rfind(')');
  if (close == std::string::npos) return {};
  std::istringstream rest(text.substr(close + 1));
  std::vector<std::string> fields;
  std::string f;
  while (rest >> f) fields.push_back(f);
  return fields;  // fields[0] is field 3 (state)
}

// The environment for a child: ours with `extra` set.
std::vector<std::string> childEnvironment(const std::vector<std::pair<std::string, std::string>>& extra) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string entry(*e);
    bool replaced = false;
    for (const auto& [k, v] : extra) replaced = replaced || entry.compare(0, k.size() + 1, k + "=") == 0;
    if (!replaced) env.push_back(entry);
  }
  for (const auto& [k, v] : extra) env.push_back(k + "=" + v);
  return env;
}

std::vector<char*> pointers(std::vector<std::string>& strings) {
  std::vector<char*> p;
  for (std::string& s : strings) p.push_back(s.data());
  p.push_back(nullptr);
  return p;
}

}  // namespace

std::string findProgram(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string full = (dir.empty() ? "." : dir) + "/" + name;
    if (access(full.c_str(), X_OK) == 0) return full;
  }
  return "";
}

pid_t spawnSession(const SpawnRequest& request) {
  if (request.argv.empty()) throw std::invalid_argument("spawnSession: no program");
  const std::string program = findProgram(request.argv[0]);
  if (program.empty()) throw std::runtime_error("cannot find the program " + request.argv[0]);
  std::vector<std::string> args = request.argv, env = childEnvironment(request.env);
  std::vector<char*> argv = pointers(args), envp = pointers(env);
  const int log = open(request.logPath.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log < 0) throw std::runtime_error("cannot open the log " + request.logPath + ": " + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) {
    close(log);
    throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Only async-signal-safe calls from here on (the parent has threads).
    setsid();
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, 0);
    dup2(log, 1);
    dup2(log, 2);
    if (!request.workDir.empty() && chdir(request.workDir.c_str()) != 0) {
      const char msg[] = "spawn: cannot change to the work folder\n";
      (void)!write(2, msg, sizeof msg - 1);
      _exit(127);
    }
    execve(program.c_str(), argv.data(), envp.data());
    const char msg[] = "spawn: exec failed\n";
    (void)!write(2, msg, sizeof msg - 1);
    _exit(127);
  }
  close(log);
  return pid;
}

std::vector<pid_t> sessionMembers(pid_t sid) {
  std::vector<pid_t> members;
  DIR* proc = opendir("/proc");
  if (!proc) return members;
  while (const dirent* e = readdir(proc)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (pid <= 0 || *end != 0) continue;
    const std::vector<std::string> f = statFields(pid_t(pid));
    // f[0] = state (field 3), f[3] = session (field 6)
    if (f.size() > 3 && f[0] != "Z" && f[0] != "X" && std::strtol(f[3].c_str(), nullptr, 10) == sid)
      members.push_back(pid_t(pid));
  }
  closedir(proc);
  return members;
}

void signalSession(pid_t sid, int signal) {
  for (pid_t p : sessionMembers(sid)) kill(p, signal);
}

uint64_t processStartTime(pid_t pid) {
  const std::vector<std::string> f = statFields(pid);
  if (f.size() < 20 || f[0] == "Z" || f[0] == "X") return 0;
  return std::strtoull(f[19].c_str(), nullptr, 10);  // field 22
}

CommandResult runCommand(const std::vector<std::string>& argv, double timeoutSeconds,
                         const std::vector<std::pair<std::string, std::string>>& extraEnv) {
  CommandResult result;
  const std::string program = findProgram(argv.at(0));
  if (program.empty()) {
    result.output = "cannot find the program " + argv[0];
    return result;
  }
  std::vector<std::string> args = argv, env = childEnvironment(extraEnv);
  std::vector<char*> a = pointers(args), e = pointers(env);
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, 0);
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    execve(program.c_str(), a.data(), e.data());
    _exit(127);
  }
  close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutSeconds);
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      kill(-pid, SIGKILL);
      result.output += "\n(killed after " + std::to_string(timeoutSeconds) + " s)";
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, int(left.count())) <= 0) continue;
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    result.output.append(buf, size_t(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string tailOfFile(const std::string& path, int lines, size_t maxBytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff from = size > std::streamoff(maxBytes) ? size - std::streamoff(maxBytes) : 0;
  in.seekg(from);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  size_t pos = text.size();
  for (int i = 0; i < lines && pos != std::string::npos && pos > 0; ++i) pos = text.rfind('\n', pos - 1);
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

}  // namespace scheduler
