// The P-rank image equals the 1-rank image within 1/255, for every built-in
// dataset, every compositing strategy, both balance modes (boxes split per
// view, or fixed), views along split planes and from the poles, boxes that
// are empty or off screen, and more ranks than bricks. With fixed boxes each
// rank holds only its own box; per view, a rank holds what its memory budget
// allows and every box it renders lies in it. The 1-rank reference is
// rendered by world rank 0 alone on MPI_COMM_SELF. On simulated nodes
// (tests/cluster) "auto" composites in two levels, each node's boxes a layer
// of every view, and "shared-memory" is refused.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "farm/image/image.h"
#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "worker/compositing/strategies.h"
#include "worker/groups/frame_renderer.h"
#include "worker/groups/memory_model.h"

using namespace farm;

namespace {

int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int worldSize() {
  int s = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

JobSpec jobFor(const std::string& source, int resolution, const std::string& strategy, const std::string& effects,
              const std::string& balance = "view") {
  JobSpec job = parseJobString("<job kind=\"image\"><dataset source=\"" + source + "\" resolution=\"" +
                                   std::to_string(resolution) + "\" timesteps=\"1\"/>" + effects +
                                   "<compositing strategy=\"" + strategy + "\" radix-k=\"3\" balance=\"" + balance +
                                   "\"/><image width=\"56\" height=\"48\"/><keyframe/></job>",
                               "test.xml", "/tmp");
  return job;
}

// The rank renders only what it holds: its box of the frame's split, with the ghost layer.
void expectHoldsItsBox(const worker::FrameRenderer& r, const JobSpec& job) {
  const farm::Bounds3i need =
      worker::voxelRegion(r.split().box(r.groupRank()), r.info(), ghostVoxels(RenderSettings::fromJob(job)));
  if (need.empty()) return;
  EXPECT_EQ(need.intersect(r.loadRegion()), need) << "box " << r.split().box(r.groupRank()).toString() << " held "
                                                   << r.loadRegion().toString();
}

bool spansNodes() { return worker::NodeLayout(MPI_COMM_WORLD).spansNodes(); }

// Across nodes "shared-memory" cannot be (the preflight refuses it before a
// FrameRenderer is made); true when that is the case here, and it was refused.
bool refusedAcrossNodes(const JobSpec& job) {
  if (job.compositing != Compositing::SharedMemory || !spansNodes()) return false;
  auto src = makeVolumeSource(job.dataset);
  EXPECT_THROW(worker::FrameRenderer(MPI_COMM_WORLD, job, src), std::invalid_argument);
  return true;
}

// Max channel difference between the group's frame and rank 0's own render, on every rank.
float compare(const JobSpec& job, const OrbitView& view, worker::FrameRenderer& group, worker::FrameRenderer* alone) {
  worker::FrameRequest req{view, 0, job.keyframes.front().ranges, -1, job.image.width, job.image.height};
  const PartialImage parallel = group.render(req);
  if (const worker::NodeLayout* nodes = group.nodes()) {
    // Every node's boxes are one layer of depth in this view: it composites them first.
    const Camera cam = makeCamera(view, group.info(), job.image.width, job.image.height);
    EXPECT_TRUE(worker::nodesAreLayersOf(group.split().visibilityOrder(worker::worldToBrickCoords(cam.eye(), group.info())),
                                         *nodes));
  }
  float diff = 0;
  if (worldRank() == 0) {
    const PartialImage serial = alone->render(req);
    diff = maxAbsDifference(parallel, serial);
    EXPECT_GT(serial.occupiedRect().area(), 0) << "the view must show something";
  }
  MPI_Bcast(&diff, 1, MPI_FLOAT, 0, MPI_COMM_WORLD);
  return diff;
}

const OrbitView kViews[] = {
    {0, 90, 1},     // straight along x: looking along the split planes of y and z
    {90, 90, 1},    // straight along y
    {0, 0, 1},      // from the north pole, straight along z
    {33, 180, 1},   // from the south pole
    {45, 60, 1},    // oblique
    {200, 120, 3},  // zoomed in: some boxes are off screen
};

// The job's image from every view of kViews on all ranks against world rank 0
// alone; returns the group renderer's load region (this rank's).
Bounds3i expectEveryViewMatchesOneRank(const JobSpec& job, const std::string& what) {
  if (refusedAcrossNodes(job)) return {};
  auto src = makeVolumeSource(job.dataset);
  worker::FrameRenderer group(MPI_COMM_WORLD, job, src);
  EXPECT_EQ(group.nodes() != nullptr, spansNodes() && job.compositing == Compositing::Auto && worldSize() > 1);
  std::unique_ptr<worker::FrameRenderer> alone;
  if (worldRank() == 0) alone = std::make_unique<worker::FrameRenderer>(MPI_COMM_SELF, job, src);
  for (const OrbitView& v : kViews) {
    SCOPED_TRACE(testing::Message() << what << " view az " << v.azimuth << " zen " << v.zenith << " zoom " << v.zoom);
    EXPECT_LE(compare(job, v, group, alone.get()), 1.0f / 255);
    expectHoldsItsBox(group, job);
  }
  return group.loadRegion();
}

}  // namespace

class DistributedRender : public ::testing::TestWithParam<std::string> {};

TEST_P(DistributedRender, EveryDatasetMatchesOneRank) {
  for (const std::string source : {"gen:marschner-lobb", "gen:taylor-green", "gen:sphere-shells"})
    for (const std::string effects :
         {"", "<effects shading=\"phong\"/>", "<quality classification=\"preintegrated\"/>",
          // A step of 3 voxels: the ends of a piece reach 1.5 voxels into the neighbour's box.
          "<quality classification=\"preintegrated\" step=\"3\"/><effects shading=\"phong\"/>"})
      for (const std::string balance : {"view", "static"}) {
        const JobSpec job = jobFor(source, 40, GetParam(), effects, balance);
        const Bounds3i loaded =
            expectEveryViewMatchesOneRank(job, source + " " + effects + " balance " + balance + " strategy " + GetParam());
        // With fixed boxes each rank loaded only its box (plus ghost layer), not the volume.
        if (worldSize() > 1 && balance == "static" && !loaded.empty()) {
          EXPECT_LT(loaded.volume(), makeVolumeSource(job.dataset)->info().voxelBounds().volume());
        }
      }
}

// One brick (8^3 voxels): with 2-4 ranks every rank but one has an empty box.
TEST_P(DistributedRender, MoreRanksThanBricks) {
  expectEveryViewMatchesOneRank(jobFor("gen:sphere-shells", 8, GetParam(), ""), "one brick");
}

// A .vdb file whose dims are not multiples of the brick size, with anisotropic
// spacing and empty space (threshold): each rank reads only its clipped box.
TEST_P(DistributedRender, VdbFileMatchesOneRank) {
  // One file per rank count: the NP variants may run at the same time.
  const std::string path =
      (std::filesystem::temp_directory_path() / ("volfarm_distributed_np" + std::to_string(worldSize()) + ".vdb")).string();
  if (worldRank() == 0) {
    DenseVolume v;
    v.dims = {37, 29, 21};
    v.spacing = {1.0f, 1.5f, 2.0f};
    v.values.resize(size_t(v.dims.volume()));
    for (int k = 0; k < v.dims.z; ++k)
      for (int j = 0; j < v.dims.y; ++j)
        for (int i = 0; i < v.dims.x; ++i) {
          const float x = (i - 18) / 18.0f, y = (j - 14) / 14.0f, z = (k - 10) / 10.0f;
          v.values[v.index(i, j, k)] = std::max(0.0f, 1.0f - std::sqrt(x * x + y * y + z * z)) * (1.5f + std::sin(6 * x));
        }
    writeVdb(path, v, 0.05f, "density");
  }
  MPI_Barrier(MPI_COMM_WORLD);
  for (const std::string effects : {"", "<effects shading=\"phong\"/>"}) {
    const JobSpec job = parseJobString("<job kind=\"image\"><dataset source=\"vdb\" path=\"" + path + "\"/>" + effects +
                                           "<compositing strategy=\"" + GetParam() +
                                           "\"/><image width=\"56\" height=\"48\"/><keyframe/></job>",
                                       "vdb.xml", "/tmp");
    expectEveryViewMatchesOneRank(job, "vdb " + effects);
  }
}

// Slabs one and two voxels thin along each axis (a radial ramp in their plane):
// the outer half voxel of the extent (docs/rendering.md) splits like the rest.
TEST_P(DistributedRender, ThinSlabsMatchOneRank) {
  for (const Vec3i dims : {Vec3i{40, 40, 1}, Vec3i{1, 40, 40}, Vec3i{40, 2, 40}}) {
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("volfarm_slab_" + dims.toString() + "_np" + std::to_string(worldSize()) + ".vdb"))
                                 .string();
    if (worldRank() == 0) {
      DenseVolume v;
      v.dims = dims;
      v.values.resize(size_t(dims.volume()));
      for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
          for (int i = 0; i < dims.x; ++i)
            v.values[v.index(i, j, k)] = float(std::hypot(i - dims.x / 2.0, j - dims.y / 2.0) + std::hypot(k - dims.z / 2.0, 1.0));
      writeVdb(path, v, -INFINITY, "density");
    }
    MPI_Barrier(MPI_COMM_WORLD);
    const JobSpec job = parseJobString("<job kind=\"image\"><dataset source=\"vdb\" path=\"" + path +
                                           "\"/><transfer curves=\"6\" sigma=\"0.08\"/><compositing strategy=\"" +
                                           GetParam() + "\"/><image width=\"56\" height=\"48\"/><keyframe>" +
                                           "<range index=\"1\" alpha=\"1\"/><range index=\"4\" alpha=\"1\"/></keyframe></job>",
                                       "slab.xml", "/tmp");
    expectEveryViewMatchesOneRank(job, "slab " + dims.toString());
  }
}

// Surfaces and volume together (an opaque and a translucent isosurface, a
// translucent mesh crossing box faces, the outline outside the volume), clip
// planes and a cut-away, a scene light and shadows: every rank composites only
// its cell's hits and pieces, and the whole equals one rank.
TEST_P(DistributedRender, SceneEffectsMatchOneRank) {
  const std::string mesh = std::string(VOLFARM_TEST_DATA) + "/meshes/cube.obj";
  for (const std::string& scene :
       {std::string("<scene><isosurface value=\"1.2\" color=\"#f08c33\"/><isosurface value=\"0.6\" opacity=\"0.4\"/><outline/></scene>"),
        "<scene><mesh path=\"" + mesh + "\" coordinates=\"unit\" opacity=\"0.5\"/><light type=\"scene\" direction=\"0.3 -0.5 -1\"/>"
        "<shadows step=\"1\"/><clip-plane origin=\"0.4 0.5 0.5\" normal=\"1 0.2 0\" coordinates=\"unit\"/>"
        "<cut-away min=\"0.5 0.5 0.5\" max=\"1.2 1.2 1.2\" coordinates=\"unit\"/></scene>"})
    for (const std::string balance : {"view", "static"}) {  // static: surfaces culled to the rank's box
      const JobSpec job = parseJobString("<job kind=\"image\"><dataset source=\"gen:taylor-green\" resolution=\"40\" timesteps=\"1\"/>"
                                         "<effects shading=\"phong\"/>" + scene + "<compositing strategy=\"" + GetParam() +
                                         "\" balance=\"" + balance + "\"/><image width=\"56\" height=\"48\"/><keyframe><range index=\"1\" alpha=\"0.4\"/>"
                                         "<range index=\"3\" alpha=\"0.6\"/></keyframe></job>",
                                         "scene.xml", "/tmp");
      expectEveryViewMatchesOneRank(job, "scene " + scene + " balance " + balance);
    }
}

// Per-view splits within a memory budget: holding the whole volume (every
// node free), one box only (the fixed split), or, with 3-4 ranks, the box of
// a node of two ranks. The split moves with the view where it may, never
// leaves what the rank holds, and the image stays the 1-rank image.
TEST_P(DistributedRender, ViewBalancedSplitsAtEveryMemoryBudget) {
  const JobSpec job = jobFor("gen:taylor-green", 64, GetParam(), "");
  if (refusedAcrossNodes(job)) return;
  auto src = makeVolumeSource(job.dataset);
  std::unique_ptr<worker::FrameRenderer> alone;
  if (worldRank() == 0) alone = std::make_unique<worker::FrameRenderer>(MPI_COMM_SELF, job, src);
  // What one step of the whole volume is, as the memory model counts it (one step: no blend).
  const double whole = double(worker::heldVolumeBytes(src->info().voxelBounds(), 1));
  for (const double share : {2.0, 0.9, 0.0}) {
    const uint64_t budget = share > 0 ? uint64_t(whole * share) : 1;
    worker::FrameRenderer group(MPI_COMM_WORLD, job, src, budget);
    const int P = worldSize();
    if (share == 2.0) {
      EXPECT_EQ(group.freeParts(), P);
    } else if (share == 0.9) {
      EXPECT_EQ(group.freeParts(), P >= 3 ? 2 : 1) << "a node of two ranks holds 6 of the 8 brick slabs (with its ghost layer)";
    } else {
      EXPECT_EQ(group.freeParts(), 1);
    }
    bool moved = false;
    for (const OrbitView& v : kViews) {
      SCOPED_TRACE(testing::Message() << "budget share " << share << " strategy " << GetParam() << " view az "
                                      << v.azimuth << " zen " << v.zenith);
      EXPECT_LE(compare(job, v, group, alone.get()), 1.0f / 255);
      expectHoldsItsBox(group, job);
      for (int leaf = 0; leaf < P; ++leaf)
        moved = moved || !(group.split().box(leaf) == worker::Decomposition::build(src->info().brickGrid(),
                                                                                     src->brickWeights(), P)
                                                               .box(leaf));
    }
    if (group.freeParts() > 1) {
      EXPECT_TRUE(moved) << "per-view splits differ from the fixed one for some view";
    } else {
      EXPECT_FALSE(moved);
    }
    if (P > 1) {
      EXPECT_EQ(group.stats().groupFrames, sizeof kViews / sizeof kViews[0]);
      EXPECT_GE(group.stats().meanImbalance(), 1.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Strategies, DistributedRender,
                         ::testing::Values("auto", "binary-swap", "radix-k", "direct-send", "shared-memory"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });
