// What the scheduler does with a submitted job before it queues it: it never
// trusts the client's parse. The XML is parsed again here, strictly, with
// dataset paths confined to the data root (absolute paths, '..' and symlinks
// out of it refused, with the file and line), then held against the limits
// (image size, frame count, views, queued jobs per client) and split into
// tasks. Every refusal says what is wrong and leaves the queue untouched.
#pragma once

#include <stdexcept>
#include <string>

#include "farm/job/job_spec.h"
#include "proto/volfarm.pb.h"
#include "scheduler/job_plan.h"
#include "scheduler/server_config.h"

namespace scheduler {

class IntakeError : public std::runtime_error {
 public:
  IntakeError(volfarm::wire::Error::Code code, const std::string& message) : std::runtime_error(message), code_(code) {}
  volfarm::wire::Error::Code code() const { return code_; }

 private:
  volfarm::wire::Error::Code code_;
};

struct Intake {
  farm::JobSpec spec;
  JobPlan plan;
};

// `queuedByOwner`: the owner's queued or running jobs now.
Intake acceptJob(const volfarm::wire::SubmitRequest& request, const ServerConfig& config, int queuedByOwner);

}  // namespace scheduler
