// <scene> and <overlays> in the job file: every field read, defaults, the
// checks that need the volume, and the schema (docs/job.xsd) accepting what
// the parser accepts.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "farm/job/job_parser.h"
#include "farm/job/scene_check.h"
#include "tests/scratch_dir.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {
ParseOptions noFileChecks() {
  ParseOptions o;
  o.checkFiles = false;
  return o;
}
}  // namespace

namespace {

const char* kFullScene = R"(<job kind="video" name="vortex">
  <dataset source="gen:taylor-green" resolution="32" timesteps="3"/>
  <effects shading="phong"/>
  <video width="320" height="240" duration="1"/>
  <scene>
    <isosurface value="1.2" color="#ff8000" opacity="0.5"/>
    <isosurface value="0.25" normalized="true"/>
    <mesh path="MESHDIR/cube.obj" color="#00ff00" opacity="1" coordinates="unit"/>
    <outline color="#ffffff" radius="0.75" opacity="0.8"/>
    <light type="scene" direction="-1, -1, -2" color="#ffffee" intensity="1.5" ambient="0.2" diffuse="0.7" specular="0.4" shininess="32"/>
    <shadows step="2"/>
    <clip-plane origin="0 0 0" normal="1 0 0" coordinates="world"/>
    <cut-away min="0 0 0" max="16 16 16"/>
  </scene>
  <overlays size="0.05" color="#ffff00" shadow="false">
    <title position="lower-center">  A Taylor-Green
       vortex  </title>
    <time-label format="t = {time:.1f} s" time-start="10" time-per-step="0.5" position="upper-right"/>
    <legend position="lower-left" orientation="horizontal" title="|w|" length="0.5" opacity="false" size="0.03"/>
  </overlays>
  <keyframe time="0"/>
  <keyframe time="2"/>
</job>)";

std::string withMeshDir(std::string xml) {
  const std::string dir = std::string(VOLFARM_TEST_DATA) + "/meshes";
  for (size_t p; (p = xml.find("MESHDIR")) != std::string::npos;) xml.replace(p, 7, dir);
  return xml;
}

}  // namespace

TEST(SceneJob, ReadsEveryFieldOfSceneAndOverlays) {
  const JobSpec job = parseJobString(withMeshDir(kFullScene), "full.xml", "/tmp");
  const SceneSpec& s = job.scene;
  EXPECT_EQ(s.line, 5);
  ASSERT_EQ(s.isosurfaces.size(), 2u);
  EXPECT_EQ(s.isosurfaces[0].value, 1.2);
  EXPECT_FALSE(s.isosurfaces[0].normalized);
  EXPECT_EQ(s.isosurfaces[0].color.toHex(), "#ff8000");
  EXPECT_FLOAT_EQ(s.isosurfaces[0].opacity, 0.5f);
  EXPECT_EQ(s.isosurfaces[0].line, 6);
  EXPECT_TRUE(s.isosurfaces[1].normalized);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].coordinates, SceneCoordinates::Unit);
  EXPECT_TRUE(fs::exists(s.meshes[0].file));
  ASSERT_TRUE(s.outline);
  EXPECT_FLOAT_EQ(s.outline->radius, 0.75f);
  EXPECT_FLOAT_EQ(s.outline->opacity, 0.8f);
  EXPECT_EQ(s.light.kind, LightKind::Scene);
  EXPECT_NEAR(length(s.light.direction), 1, 1e-6);
  EXPECT_NEAR(s.light.direction.z, -2 / std::sqrt(6.0f), 1e-6);
  EXPECT_FLOAT_EQ(s.light.intensity, 1.5f);
  EXPECT_FLOAT_EQ(s.light.ambient, 0.2f);
  EXPECT_FLOAT_EQ(s.light.diffuse, 0.7f);
  EXPECT_FLOAT_EQ(s.light.specular, 0.4f);
  EXPECT_FLOAT_EQ(s.light.shininess, 32);
  ASSERT_TRUE(s.shadows);
  EXPECT_FLOAT_EQ(s.shadows->step, 2);
  ASSERT_EQ(s.clipPlanes.size(), 1u);
  EXPECT_EQ(s.clipPlanes[0].coordinates, SceneCoordinates::World);
  ASSERT_EQ(s.cutAways.size(), 1u);
  EXPECT_EQ(s.cutAways[0].max.y, 16);

  const OverlaySpec& o = job.overlays;
  ASSERT_TRUE(o.title && o.timeLabel && o.legend);
  EXPECT_EQ(o.title->text, "A Taylor-Green vortex");
  EXPECT_EQ(o.title->position, OverlayPosition::LowerCenter);
  EXPECT_FLOAT_EQ(o.title->style.size, 0.05f * 1.25f);  // titles are a quarter larger
  EXPECT_FALSE(o.title->style.shadow);
  EXPECT_EQ(o.timeLabel->format, "t = {time:.1f} s");
  EXPECT_EQ(o.timeLabel->timeStart, 10);
  EXPECT_EQ(o.timeLabel->timePerStep, 0.5);
  EXPECT_EQ(o.timeLabel->position, OverlayPosition::UpperRight);
  EXPECT_EQ(o.timeLabel->style.color.toHex(), "#ffff00");
  EXPECT_FALSE(o.legend->vertical);
  EXPECT_EQ(o.legend->title, "|w|");
  EXPECT_FLOAT_EQ(o.legend->length, 0.5f);
  EXPECT_FALSE(o.legend->opacity);
  EXPECT_FLOAT_EQ(o.legend->style.size, 0.03f);
}

TEST(SceneJob, NothingDeclaredIsNothing) {
  const JobSpec job = parseJobString(R"(<job kind="image"><dataset source="gen:marschner-lobb" resolution="16"/>
      <image width="8" height="8"/><keyframe/></job>)", "plain.xml", "/tmp");
  EXPECT_FALSE(job.scene.hasSurfaces());
  EXPECT_FALSE(job.scene.hasClipping());
  EXPECT_FALSE(job.scene.shadows);
  EXPECT_EQ(job.scene.light.line, 0);
  EXPECT_EQ(job.scene.light.kind, LightKind::Headlight);
  EXPECT_FALSE(job.overlays.any());
  EXPECT_FALSE(sceneNeedsVolumeCheck(job));
}

TEST(SceneJob, DefaultsOfAnEmptyTitleAndLabel) {
  const JobSpec job = parseJobString(R"(<job kind="image" name="My run"><dataset source="gen:marschner-lobb" resolution="16"/>
      <image width="8" height="8"/><overlays><title/><time-label/><legend/></overlays><keyframe/></job>)", "t.xml", "/tmp");
  EXPECT_EQ(job.overlays.title->text, "My run");
  EXPECT_EQ(job.overlays.timeLabel->format, "t = {time:.2f}");
  EXPECT_EQ(job.overlays.legend->position, OverlayPosition::LowerRight);
  EXPECT_TRUE(job.overlays.legend->vertical);
}

TEST(SceneJob, VdbScenesAreCheckedOnceTheVolumeIsKnown) {
  // The parser cannot know a file's value range: checkScene does, with the line of the element.
  JobSpec job = parseJobString(R"(<job kind="image"><dataset source="vdb" path="x.vdb"/>
      <scene>
        <isosurface value="40"/>
        <clip-plane origin="0 0 5" normal="0 0 -1"/>
      </scene>
      <image width="8" height="8"/><keyframe/></job>)", "v.xml", "/tmp", noFileChecks());
  EXPECT_TRUE(sceneNeedsVolumeCheck(job));
  VolumeInfo info;
  info.dims = {10, 10, 10};
  info.valueMin = 0;
  info.valueMax = 100;
  EXPECT_NO_THROW(checkScene(job, info));  // 40 in [0, 100]; the plane keeps z <= 5
  job.scene.clipPlanes[0].origin.z = 0;   // keeps z <= 0: the face z = 0 alone, a sheet without volume
  EXPECT_THROW(checkScene(job, info), JobError);
}

TEST(SceneJob, CheckSceneRefusesWithTheElementsLine) {
  JobSpec job = parseJobString(R"(<job kind="image"><dataset source="vdb" path="x.vdb"/>
      <scene>
        <isosurface value="40"/>
        <clip-plane origin="5 5 5" normal="0 0 1"/>
        <clip-plane origin="5 5 4" normal="0 0 -1"/>
      </scene>
      <image width="8" height="8"/><keyframe/></job>)", "v.xml", "/tmp", noFileChecks());
  VolumeInfo info;
  info.dims = {10, 10, 10};
  info.valueMin = 0;
  info.valueMax = 30;
  try {
    checkScene(job, info);
    FAIL() << "accepted an isovalue above the range";
  } catch (const JobError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("outside the dataset's value range [0, 30]"), std::string::npos) << e.what();
  }
  info.valueMax = 100;
  try {
    checkScene(job, info);
    FAIL() << "accepted clip planes that keep z >= 5 and z <= 4";
  } catch (const JobError& e) {
    EXPECT_EQ(e.line(), 5);
    EXPECT_NE(std::string(e.what()).find("clip-plane removes all"), std::string::npos) << e.what();
  }
}

// docs/job.xsd must accept every example and every scene the parser accepts.
TEST(JobSchema, ExamplesAndAFullSceneValidate) {
  if (std::system("xmllint --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "xmllint (libxml2-utils) is not installed";
  const std::string xsd = std::string(VOLFARM_SOURCE_DIR) + "/docs/job.xsd";
  const fs::path full = farmtest::processScratchDir() / "full_scene.xml";
  std::ofstream(full) << withMeshDir(kFullScene);
  std::vector<std::string> files = {full.string()};
  for (const auto& e : fs::directory_iterator(std::string(VOLFARM_SOURCE_DIR) + "/examples"))
    if (e.path().extension() == ".xml") files.push_back(e.path().string());
  for (const std::string& f : files) {
    const std::string cmd = "xmllint --noout --schema " + xsd + " " + f + " > /dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << "does not validate: " << f;
  }
}
