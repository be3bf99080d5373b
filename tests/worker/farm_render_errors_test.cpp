// Errors before work, as a user meets them: the real farm-render, alone and
// under `mpirun -np 2`. A user error must be found before any rendering, print
// exactly one "farm-render: error:" line that names the user's path (never a
// temporary), exit with code 2 without OpenMPI's MPI_ABORT banner, and leave
// nothing behind. (A failure in the middle of a job still aborts: see
// failure_test.cpp and farm_render_kill_test.cpp.)
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kFarmRender = VOLFARM_BINARY_DIR "/worker/farm-render";
const std::string kFarmConvert = VOLFARM_BINARY_DIR "/tools/farm-convert";

struct Result {
  int exitCode;
  std::string output;  // stdout and stderr
};

Result run(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, out};
}

std::vector<std::string> linesWith(const std::string& text, const std::string& what) {
  std::vector<std::string> found;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find(what) != std::string::npos) found.push_back(line);
  return found;
}

// One rank without mpirun, and two ranks under mpirun.
struct Ranks {
  int np;
  std::string prefix() const {
    if (np == 1) return "";
    return std::string(MPIEXEC) + " --allow-run-as-root --oversubscribe -np " + std::to_string(np) + " ";
  }
};

void PrintTo(const Ranks& r, std::ostream* os) { *os << r.np << (r.np == 1 ? " rank" : " ranks under mpirun"); }

class FarmRenderErrors : public ::testing::TestWithParam<Ranks> {
 protected:
  void SetUp() override {
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->name());
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = fs::path(VOLFARM_BINARY_DIR) / "tests" / "worker" / "errors_outputs" / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }

  fs::path path(const std::string& name) const { return dir_ / name; }
  fs::path job(const std::string& name, const std::string& xml) const {
    std::ofstream(path(name)) << xml;
    return path(name);
  }
  Result farmRender(const std::string& args) const { return run(GetParam().prefix() + kFarmRender + " " + args); }

  // A small .vdb made by farm-convert: a ramp of 8^3 float voxels.
  fs::path vdb(const std::string& name, const std::string& grid = "density") const {
    const fs::path raw = path("ramp.raw");
    if (!fs::exists(raw)) {
      std::vector<float> v(512);
      for (size_t i = 0; i < v.size(); ++i) v[i] = float(i % 8) + 1;
      std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
    }
    const Result r = run(kFarmConvert + " " + raw.string() + " --dims 8,8,8 --type float32 --grid " + grid + " -o " +
                      path(name).string());
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return path(name);
  }

  // The verdict every user error must get.
  void expectUserError(const Result& r, const std::string& mustName, const std::string& what) const {
    SCOPED_TRACE(r.output);
    EXPECT_EQ(r.exitCode, 2);
    const std::vector<std::string> errors = linesWith(r.output, "farm-render: error: ");
    ASSERT_EQ(errors.size(), 1u) << "exactly one error line";
    EXPECT_NE(errors[0].find(mustName), std::string::npos) << "names the user's path";
    EXPECT_NE(errors[0].find(what), std::string::npos);
    EXPECT_EQ(errors[0].find(".partial"), std::string::npos) << "never a temporary";
    EXPECT_EQ(r.output.find("MPI_ABORT"), std::string::npos) << "no abort banner";
    EXPECT_EQ(r.output.find("failed:"), std::string::npos) << "no 'rank R failed' line";
    EXPECT_EQ(r.output.find("render statistics"), std::string::npos) << "refused before rendering";
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << "left " << e.path();
  }

  static constexpr const char* kImageJob =
      R"(<job kind="image"><dataset source="gen:marschner-lobb" resolution="16"/><image width="24" height="16"/><keyframe/></job>)";
  fs::path dir_;
};

}  // namespace

TEST_P(FarmRenderErrors, OutputFolderThatDoesNotExist) {
  const fs::path j = job("job.xml", kImageJob), out = path("no-such-folder") / "image.png";
  const Result r = farmRender(j.string() + " -o " + out.string());
  expectUserError(r, out.string(), "does not exist");
  EXPECT_FALSE(fs::exists(out.parent_path()));
}

TEST_P(FarmRenderErrors, OutputFolderThatTakesNoFiles) {
  // Even root cannot create files in /proc: the check creates a probe file instead of trusting access(2).
  const Result r = farmRender(job("job.xml", kImageJob).string() + " -o /proc/volfarm-test.png");
  expectUserError(r, "/proc/volfarm-test.png", "cannot create files in /proc");
}

TEST_P(FarmRenderErrors, ImageExtensionNotAnImageFormat) {
  const fs::path out = path("image.bmp");
  const Result r = farmRender(job("job.xml", kImageJob).string() + " -o " + out.string());
  expectUserError(r, out.string(), "an image job writes .png, .jpg/.jpeg or .raw/.rgba files, not .bmp");
  EXPECT_FALSE(fs::exists(out)) << "no PNG bytes under a .bmp name";
}

TEST_P(FarmRenderErrors, ExtensionDisagreesWithTheJobsFormat) {
  const fs::path j = job("job.xml", "<job kind=\"image\">\n<dataset source=\"gen:marschner-lobb\" resolution=\"16\"/>\n"
                                    "<image width=\"24\" height=\"16\" format=\"jpeg\"/>\n<keyframe/>\n</job>\n");
  const fs::path out = path("image.png");
  const Result r = farmRender(j.string() + " -o " + out.string());
  expectUserError(r, out.string(), "names a .png file, but the job asks for format=\"jpeg\" (" + j.string() + ":3)");
  EXPECT_FALSE(fs::exists(out));
}

TEST_P(FarmRenderErrors, WithoutAFormatTheExtensionDecides) {
  const fs::path out = path("image.JPG");
  const Result r = farmRender(job("job.xml", kImageJob).string() + " -o " + out.string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::ifstream in(out, std::ios::binary);
  unsigned char magic[2] = {0, 0};
  in.read(reinterpret_cast<char*>(magic), 2);
  EXPECT_EQ(magic[0], 0xFF);
  EXPECT_EQ(magic[1], 0xD8) << "a JPEG";
}

TEST_P(FarmRenderErrors, VideoJobNeedsTheContainersExtension) {
  const fs::path j = job("video.xml", R"(<job kind="video"><dataset source="gen:marschner-lobb" resolution="16"/>
    <video width="32" height="16" duration="0.2"/><keyframe/></job>)");
  const fs::path out = path("tour.mp4");
  expectUserError(farmRender(j.string() + " -o " + out.string()), out.string(), "writes a .mkv file, not .mp4");
  EXPECT_FALSE(fs::exists(out));
}

TEST_P(FarmRenderErrors, SamplesJobWritesAFolder) {
  const fs::path j = job("samples.xml", R"(<job kind="samples"><dataset source="gen:marschner-lobb" resolution="16"/>
    <samples zenith-steps="1" azimuth-steps="2" width="16" height="16"/></job>)");
  expectUserError(farmRender(j.string() + " -o " + path("strips.png").string()), path("strips.png").string(),
                  "a samples job writes a folder");
  std::ofstream(path("a-file")) << "x";
  expectUserError(farmRender(j.string() + " -o " + path("a-file").string()), path("a-file").string(),
                  "exists and is not a folder");
}

TEST_P(FarmRenderErrors, MissingGrid) {
  vdb("ramp.vdb");
  const fs::path j = job("job.xml", R"(<job kind="image"><dataset source="vdb" path="ramp.vdb" grid="temperature"/>
    <image width="16" height="16"/><keyframe/></job>)");
  expectUserError(farmRender(j.string() + " -o " + path("out.png").string()), path("ramp.vdb").string(),
                  "no grid named 'temperature' (grids: density (float))");
  EXPECT_FALSE(fs::exists(path("out.png")));
}

TEST_P(FarmRenderErrors, GridMissingInOneTimeStep) {
  vdb("step_0.vdb");
  vdb("step_1.vdb", "temperature");
  const fs::path j = job("job.xml", R"(<job kind="video"><dataset source="vdb" path="step_*.vdb" grid="density"/>
    <video width="32" height="16" duration="0.2"/><keyframe/><keyframe time="1"/></job>)");
  expectUserError(farmRender(j.string() + " -o " + path("out.mkv").string()), path("step_1.vdb").string(),
                  "no grid named 'density'");
}

TEST_P(FarmRenderErrors, UnreadableFile) {
  std::ofstream(path("junk.vdb")) << "this is not an OpenVDB file\n";
  const fs::path j = job("job.xml", R"(<job kind="image"><dataset source="vdb" path="junk.vdb"/>
    <image width="16" height="16"/><keyframe/></job>)");
  expectUserError(farmRender(j.string() + " -o " + path("out.png").string()), path("junk.vdb").string(),
                  "not an OpenVDB file");
}

// A .vdb cut short (a copy that stopped, a full disk) is refused at once, in one
// short line, wherever it was cut: OpenVDB once read a length from the cut file
// as a string of gigabytes and put it in its message.
TEST_P(FarmRenderErrors, TruncatedFileIsRefusedInOneShortLine) {
  const fs::path whole = vdb("whole.vdb");
  std::ifstream in(whole, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path j = job("job.xml", R"(<job kind="image"><dataset source="vdb" path="cut.vdb"/>
    <image width="16" height="16"/><keyframe/></job>)");
  for (const double part : {0.03, 0.33, 0.5, 0.9, 0.99}) {
    SCOPED_TRACE(part);
    std::ofstream(path("cut.vdb"), std::ios::binary) << bytes.substr(0, size_t(double(bytes.size()) * part));
    const Result r = farmRender(j.string() + " -o " + path("out.png").string());
    expectUserError(r, path("cut.vdb").string(), "not a complete OpenVDB file");
    EXPECT_NE(r.output.find("(truncated?)"), std::string::npos);
    EXPECT_LT(r.output.size(), 1000u) << "one short line per rank at most";
  }
}

TEST_P(FarmRenderErrors, NotEnoughMemorySaysWhatWouldFit) {
  // 64^3 floats = 1 MiB of volume, 1.5 MiB with padding and ghosts.
  const fs::path j = job("video.xml", R"(<job kind="video"><dataset source="gen:marschner-lobb" resolution="64"/>
    <video width="32" height="16" duration="0.2"/><compositing group-size="1"/><keyframe/></job>)");
  const fs::path out = path("out.mkv");
  const Result r = farmRender(j.string() + " -o " + out.string() + " --memory-per-rank 1M");
  expectUserError(r, "1.5 MiB of volume, 1 time step in render groups of 1 rank", "not enough memory");
  if (GetParam().np == 2)
    EXPECT_NE(r.output.find("use render groups of at least 2 ranks (--group-size 2"), std::string::npos) << r.output;
  else
    EXPECT_NE(r.output.find("it needs at least 2 ranks per render group"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  // With room for it, the same job renders.
  const Result ok = farmRender(j.string() + " -o " + out.string() + " --memory-per-rank 64M");
  EXPECT_EQ(ok.exitCode, 0) << ok.output;
  EXPECT_TRUE(fs::exists(out));
}

TEST_P(FarmRenderErrors, GapInATimeSeriesIsNamedOnce) {
  for (const char* step : {"step_0.vdb", "step_1.vdb", "step_3.vdb"}) vdb(step);
  const fs::path j = job("job.xml", R"(<job kind="image"><dataset source="vdb" path="step_*.vdb"/>
    <image width="16" height="16"/><keyframe time="2"/></job>)");
  const Result r = farmRender(j.string() + " -o " + path("out.png").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const std::vector<std::string> warnings = linesWith(r.output, "without step_2.vdb");
  ASSERT_EQ(warnings.size(), 1u) << "one warning, from rank 0 only:\n" << r.output;
  EXPECT_NE(warnings[0].find(j.string() + ":1: dataset path: time series: 'step_*.vdb' matches 3 files numbered 0 to 3"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("they become time steps 0 to 2"), std::string::npos) << warnings[0];

  // Stating the number of steps turns the gap into an error.
  const fs::path strict = job("strict.xml", R"(<job kind="image"><dataset source="vdb" path="step_*.vdb" timesteps="4"/>
    <image width="16" height="16"/><keyframe time="2"/></job>)");
  expectUserError(farmRender(strict.string() + " -o " + path("strict.png").string()), strict.string() + ":1:",
                  "timesteps=\"4\" but path names 3 files (time series: 'step_*.vdb' matches 3 files numbered 0 to 3, "
                  "without step_2.vdb");
}

INSTANTIATE_TEST_SUITE_P(Ranks, FarmRenderErrors, ::testing::Values(Ranks{1}, Ranks{2}),
                         [](const ::testing::TestParamInfo<Ranks>& p) { return "np" + std::to_string(p.param.np); });
