#include "worker/jobs/job_preflight.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "farm/core/bounded_text.h"
#include "farm/io/dataset_source.h"
#include "farm/job/output_check.h"
#include "farm/samples/sample_layout.h"
#include "worker/compositing/node_layout.h"
#include "worker/groups/job_groups.h"
#include "worker/groups/render_groups.h"

namespace worker {

namespace fs = std::filesystem;

namespace {

// Every rank learns whether any rank has an error; the lowest such rank prints its own.
bool allRanksFine(const std::string& error, MPI_Comm world) {
  int rank = 0;
  MPI_Comm_rank(world, &rank);
  int mine = error.empty() ? INT_MAX : rank, first = INT_MAX;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, world);
  if (first == rank) {
    std::string where;
    if (rank > 0) {
      char host[256] = "?";
      gethostname(host, sizeof host - 1);
      where = " (rank " + std::to_string(rank) + " on " + host + ")";
    }
    // One fprintf: one line, not interleaved with other ranks' output.
    std::fprintf(stderr, "farm-render: error: %s%s\n", farm::boundedText(error).c_str(), where.c_str());
    std::fflush(stderr);
  }
  return first == INT_MAX;
}

int groupSizeOf(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks, uint64_t budget) {
  if (job.kind == farm::JobKind::Image) return ranks;                          // one FrameRenderer over the world
  if (job.kind == farm::JobKind::Samples && job.samples.depth) return 1;       // depth layers: whole rays per rank
  return groupSizeChoice(job, info, timesteps, ranks, budget).groupSize;
}

// "node1, node2 and node3"
std::string namesOf(const std::vector<int>& nodeList, const NodeLayout& layout) {
  std::string s;
  for (size_t i = 0; i < nodeList.size(); ++i)
    s += (i == 0 ? "" : i + 1 == nodeList.size() ? " and " : ", ") + layout.nodeName(nodeList[i]);
  return s;
}

// Every rank learns which ranks set `flag`; the nodes of those ranks, and of the others.
std::pair<std::vector<int>, std::vector<int>> nodesWhere(bool flag, bool takesPart, const NodeLayout& layout,
                                                         MPI_Comm world) {
  int mine = takesPart ? (flag ? 1 : 0) : -1;
  std::vector<int> all(size_t(layout.ranks()));
  MPI_Allgather(&mine, 1, MPI_INT, all.data(), 1, MPI_INT, world);
  std::vector<int> yes, no;
  for (int r = 0; r < layout.ranks(); ++r) {
    if (all[size_t(r)] < 0) continue;
    std::vector<int>& list = all[size_t(r)] ? yes : no;
    if (std::find(list.begin(), list.end(), layout.nodeOf(r)) == list.end()) list.push_back(layout.nodeOf(r));
  }
  return {yes, no};
}

constexpr const char* kSharedOutput =
    ": every node of a run must see the output's folder; a node's own folder (its /tmp) or storage the nodes do not "
    "share cannot take the output";

}  // namespace

bool outputSeenByEveryNode(const farm::JobSpec& job, const std::string& output, const NodeLayout& layout,
                           MPI_Comm world) {
  int rank = 0;
  MPI_Comm_rank(world, &rank);
  // Each node's leader checks what rank 0 would (every rank of a samples job writes).
  const bool checks = layout.isLeader() || job.kind == farm::JobKind::Samples;
  std::string error;
  if (checks) {
    try {
      farm::checkOutput(job, output);
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  const auto [failing, fine] = nodesWhere(!error.empty(), checks, layout, world);
  if (!failing.empty()) {
    if (!error.empty())
      error += " on " + namesOf(failing, layout) +
               (fine.empty() ? "" : " (" + namesOf(fine, layout) + (fine.size() == 1 ? " sees it)" : " see it)")) +
               kSharedOutput;
    return allRanksFine(error, world);
  }
  // Each node sees a folder by that name: the same one? Rank 0 leaves a file there.
  fs::path target = fs::absolute(output);
  if (target.filename().empty()) target = target.parent_path();  // a samples folder given as "out/"
  const fs::path folder = target.parent_path();
  std::string probe;
  if (rank == 0) {
    probe = (folder / (".volfarm-probe-" + std::to_string(getpid()) + "-" + std::to_string(std::random_device{}()))).string();
    std::ofstream(probe) << "farm-render checks that every node sees this folder\n";
  }
  int length = int(probe.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, world);
  probe.resize(size_t(length));
  MPI_Bcast(probe.data(), length, MPI_CHAR, 0, world);
  std::error_code ec;
  const bool sees = !layout.isLeader() || fs::exists(probe, ec);
  const auto [blind, seeing] = nodesWhere(!sees, layout.isLeader(), layout, world);
  if (rank == 0) fs::remove(probe, ec);
  if (!blind.empty() && !sees)
    error = "output " + output + ": " + namesOf(blind, layout) + (blind.size() == 1 ? " sees" : " see") +
            " another folder " + folder.string() + " than " + layout.nodeName(layout.nodeOf(0)) +
            ", where rank 0 writes the output (not storage the nodes share)" + kSharedOutput;
  return allRanksFine(error, world);
}

RankMemory estimateRankMemory(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks,
                              uint64_t budget) {
  RankMemory m;
  m.groupSize = groupSizeOf(job, info, timesteps, ranks, budget);
  m.volumeBytes = chooseGroupSize(ranks, volumeHeldBytes(job, info, timesteps), budget, m.groupSize).bytesPerRank;
  int w = job.image.width, h = job.image.height;
  if (job.kind == farm::JobKind::Video) w = job.video.width, h = job.video.height;
  if (job.kind == farm::JobKind::Samples) w = job.samples.width, h = job.samples.height;
  m.imageBytes = frameBufferBytes(w, h);
  return m;
}

std::string memoryProblem(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks,
                          uint64_t budget, const std::string& budgetSource) {
  const RankMemory m = estimateRankMemory(job, info, timesteps, ranks, budget);
  const int steps = stepsHeld(job.effects.timeBlend, timesteps);
  if (budget == 0 || m.total() <= budget) return "";
  std::ostringstream os;
  os << "not enough memory: a rank would hold about " << bytesText(m.total()) << " (" << bytesText(m.volumeBytes)
     << " of volume, " << steps << " time step" << (steps == 1 ? "" : "s")
     << " in render groups of " << m.groupSize << " rank" << (m.groupSize == 1 ? "" : "s") << ", "
     << bytesText(m.imageBytes) << " of image buffers) but has " << bytesText(budget) << " (" << budgetSource << ")";
  if (m.imageBytes >= budget) {
    os << "; the image buffers alone do not fit: render a smaller image or give each rank more memory";
    return os.str();
  }
  const uint64_t wholeVolume = volumeHeldBytes(job, info, timesteps);
  const uint64_t fitting = uint64_t(std::ceil(double(wholeVolume) / double(budget - m.imageBytes)));
  const char* spread = " (ranks on one node share its memory: spread them over more nodes)";
  if (job.kind == farm::JobKind::Image)
    os << "; an image job renders on all ranks together: run it on at least " << fitting << " ranks" << spread;
  else if (job.kind == farm::JobKind::Samples && job.samples.depth)
    os << "; depth layers render on groups of one rank: give each rank more memory or leave depth off";
  else if (fitting <= uint64_t(ranks))
    os << "; use render groups of at least " << fitting << " ranks (--group-size " << fitting
       << ", or 0 to choose automatically)";
  else
    os << "; it needs at least " << fitting << " ranks per render group: run on at least " << fitting << " ranks"
       << (job.groupSize > 0 ? " with --group-size 0 or " + std::to_string(fitting) : std::string()) << spread;
  return os.str();
}

std::string compositingProblem(const farm::JobSpec& job, int groupSize, const NodeLayout& nodes) {
  if (job.compositing != farm::Compositing::SharedMemory || groupSize <= 1) return "";
  for (int g = 0; g < RenderGroups::groupCountOf(nodes.ranks(), groupSize); ++g) {
    std::vector<int> on;  // nodes of group g's ranks
    for (int r = 0; r < nodes.ranks(); ++r)
      if (RenderGroups::groupOf(r, nodes.ranks(), groupSize) == g &&
          std::find(on.begin(), on.end(), nodes.nodeOf(r)) == on.end())
        on.push_back(nodes.nodeOf(r));
    if (on.size() < 2) continue;
    std::ostringstream os;
    if (job.compositingLine > 0)
      os << job.sourceFile << ":" << job.compositingLine << ": <compositing strategy=\"shared-memory\">";
    else
      os << "--compositing shared-memory";
    os << " needs every rank of a render group on one node, but render group " << g << " has ranks on ";
    for (size_t i = 0; i < on.size(); ++i)
      os << (i == 0 ? "" : i + 1 == on.size() ? " and " : ", ") << nodes.nodeName(on[i]);
    os << ": use strategy \"auto\" (shared memory within each node, messages between nodes), a message strategy, "
          "or render groups that fit on one node (--group-size)";
    return os.str();
  }
  return "";
}

std::optional<std::shared_ptr<const farm::VolumeSource>> prepareJob(const farm::JobSpec& job, const std::string& output,
                                                                    MPI_Comm world) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(world, &rank);
  MPI_Comm_size(world, &ranks);
  // Across nodes: which node each rank is on (collective).
  std::unique_ptr<NodeLayout> nodes;
  if (ranks > 1) nodes = std::make_unique<NodeLayout>(world);
  if (nodes && nodes->spansNodes()) {
    if (!outputSeenByEveryNode(job, output, *nodes, world)) return std::nullopt;
  }
  std::string error;
  std::shared_ptr<const farm::VolumeSource> source;
  try {
    if (!output.empty() && (rank == 0 || job.kind == farm::JobKind::Samples)) farm::checkOutput(job, output);
    source = farm::makeVolumeSource(job.dataset);  // opens every time step's file and finds the grid
    if (job.kind == farm::JobKind::Samples) (void)farm::makeSampleLayout(job, source->timesteps());
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!allRanksFine(error, world)) return std::nullopt;

  // Collective: every node's memory over its ranks; the node with the least share sets the budget.
  const MemoryBudget budget = memoryBudget(job, world);
  error = memoryProblem(job, source->info(), source->timesteps(), ranks, budget.perRank,
                        job.memoryPerRank > 0 ? "--memory-per-rank" : budget.text() + "; --memory-per-rank sets it");
  if (!allRanksFine(error, world)) return std::nullopt;

  if (nodes) {
    error = compositingProblem(job, groupSizeOf(job, source->info(), source->timesteps(), ranks, budget.perRank), *nodes);
    if (!allRanksFine(error, world)) return std::nullopt;
  }
  return source;
}

}  // namespace worker
