// A job as clients see it (proto JobStatus): state, progress over all its
// tasks (frames, views or images done), an estimate of the time left, and
// optionally each task with its attempts and last error.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "proto/volfarm.pb.h"
#include "scheduler/job_store.h"

namespace scheduler {

// Live progress of running tasks, newer than the database (done; -1 = none).
using LiveDone = std::function<int(const TaskRow&)>;
// Where a running task's attempt runs ("node1:2,node2:2"; "" unknown).
using LiveNodes = std::function<std::string(const TaskRow&)>;

// `accuracy`: the tasks' estimated errors (task_accuracy.h), by task index.
volfarm::wire::JobStatus describeJob(const JobRow& job, const std::vector<TaskRow>& tasks, bool withTasks,
                                     const LiveDone& live, double now, const std::map<int, std::string>& accuracy = {},
                                     const LiveNodes& nodes = {});

// "0-24" for a chunk, "" for a whole job.
std::string rangeText(const TaskRow& task);

}  // namespace scheduler
