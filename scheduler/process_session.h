// Child processes in sessions of their own. A task's mpirun starts its ranks
// in process groups of their own, but they stay in mpirun's session; so a
// session is what "the task's processes" means here, and ending a task ends
// every process of its session: none is left orphaned.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace scheduler {

struct SpawnRequest {
  std::vector<std::string> argv;  // argv[0] is looked up in PATH when it has no '/'
  std::vector<std::pair<std::string, std::string>> env;  // added to (or replacing in) ours
  std::string logPath;  // stdout and stderr are appended here; stdin is /dev/null
  std::string workDir;  // "" = ours
};

// Starts the program as the leader of a new session (setsid). Throws
// std::runtime_error when it cannot be started (the reason is in the log too).
pid_t spawnSession(const SpawnRequest& request);

// Every live process whose session is `sid` (zombies excluded).
std::vector<pid_t> sessionMembers(pid_t sid);
void signalSession(pid_t sid, int signal);

// Field 22 of /proc/PID/stat (clock ticks after boot), 0 when there is no such
// process: with the pid it names one process, even after pid reuse.
uint64_t processStartTime(pid_t pid);

// The full path of a program: as given when it has a '/', else from PATH; ""
// when not found.
std::string findProgram(const std::string& name);

struct CommandResult {
  int exitCode = -1;   // 128 + signal when killed, -1 when it could not run
  std::string output;  // stdout and stderr
};
// Runs a short command to its end (sbatch, squeue, scancel), killed after
// `timeoutSeconds`.
CommandResult runCommand(const std::vector<std::string>& argv, double timeoutSeconds,
                         const std::vector<std::pair<std::string, std::string>>& env = {});

// The last `lines` lines of a file ("" when unreadable), for error messages.
std::string tailOfFile(const std::string& path, int lines, size_t maxBytes = 4096);

}  // namespace scheduler
