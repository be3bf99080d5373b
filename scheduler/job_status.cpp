#include "scheduler/job_status.h"

#include "scheduler/task_accuracy.h"

namespace scheduler {

namespace pb = volfarm::wire;

std::string rangeText(const TaskRow& t) {
  if (t.first < 0) return "";
  return std::to_string(t.first) + "-" + std::to_string(t.last);
}

pb::JobStatus describeJob(const JobRow& job, const std::vector<TaskRow>& tasks, bool withTasks, const LiveDone& live,
                          double now, const std::map<int, std::string>& accuracy, const LiveNodes& nodes) {
  pb::JobStatus s;
  s.set_job_id(std::to_string(job.id));
  s.set_name(job.name);
  s.set_kind(job.kind);
  s.set_state(pb::State(int(job.state)));
  s.set_priority(job.priority);
  s.set_owner(job.owner);
  s.set_submitted_at(job.submittedAt);
  s.set_started_at(job.startedAt);
  s.set_finished_at(job.finishedAt);
  s.set_unit(job.unit);
  s.set_total(job.total);
  s.set_error(job.error);
  s.set_volfarm_version(job.volfarmVersion);
  if (job.state == State::Done) s.set_result(job.result);
  int done = 0;
  bool assembling = false, rendering = false;  // an assembly that follows its segments starts while they render
  for (const TaskRow& t : tasks) {
    int d = t.state == State::Done ? t.total : t.done;
    if (t.state == State::Running && live) {
      const int l = live(t);
      if (l >= 0) d = l;
    }
    if (t.kind == TaskKind::Render) done += d;
    assembling = assembling || (t.kind == TaskKind::Assemble && t.state == State::Running);
    rendering = rendering || (t.kind == TaskKind::Render && t.state != State::Done);
    if (withTasks) {
      pb::TaskStatus& ts = *s.add_tasks();
      ts.set_index(t.index);
      ts.set_kind(toString(t.kind));
      ts.set_range(rangeText(t));
      ts.set_state(pb::State(int(t.state)));
      ts.set_attempts(t.attempts);
      ts.set_error(t.error);
      ts.set_done(d);
      ts.set_total(t.total);
      if (const auto a = accuracy.find(t.index); a != accuracy.end()) ts.set_accuracy(accuracyLineOf(a->second));
      if (t.state == State::Running && nodes) ts.set_nodes(nodes(t));
    }
  }
  s.set_done(std::min(done, job.total));
  switch (job.state) {
    case State::Queued: s.set_stage("queued"); break;
    case State::Running: s.set_stage(assembling && !rendering ? "assemble" : "render"); break;
    default: s.set_stage(toString(job.state));
  }
  double eta = -1;
  if (job.state == State::Running && s.done() > 0 && job.startedAt > 0) {
    const double elapsed = std::max(1e-3, now - job.startedAt);
    eta = elapsed / s.done() * (job.total - s.done());
  } else if (job.state == State::Done) {
    eta = 0;
  }
  s.set_eta_seconds(eta);
  s.set_accuracy(jobAccuracyLine(accuracy));
  return s;
}

}  // namespace scheduler
