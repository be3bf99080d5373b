// farm-render --serve: a warm session. Its ranks stay up between tasks with
// the volumes they loaded (held_volumes.h); world rank 0 takes tasks from
// farm-scheduler (session_channel.h), every rank receives each task from
// rank 0 and checks that all hold the same one before it starts. A task is a
// farm-render command line, run as a cold launch runs it (render_command.h),
// with every rank's output appended to the task's log.
//
// The session ends when the scheduler says so (its idle time ran out), when
// the scheduler has not answered for --session-orphan seconds while idle (it
// died: no session is left running unknown), or with its task when a rank
// fails (MPI_Abort) or the scheduler stops the task (the reporter's exit).
#pragma once

#include <string>
#include <vector>

namespace worker {

// Collective over MPI_COMM_WORLD; `args` is farm-render's command line with
// --serve. Returns the exit code.
int serveSession(const std::vector<std::string>& args);

}  // namespace worker
