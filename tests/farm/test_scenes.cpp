#include <gtest/gtest.h>

#include "test_scenes.h"

#include <cmath>

#include "farm/render/frame_setup.h"
#include "farm/transfer/transfer_function.h"

namespace farmtest {

std::shared_ptr<farm::BrickVolume> volumeOf(int dims, const std::function<float(int, int, int)>& f, float vmin,
                                            float vmax) {
  farm::VolumeInfo info;
  info.name = "test";
  info.dims = {dims, dims, dims};
  info.valueMin = vmin;
  info.valueMax = vmax;
  auto v = std::make_shared<farm::BrickVolume>(info, info.voxelBounds());
  v->fill(f);
  v->finalize();
  return v;
}

farm::TransferTable constantTable(farm::Color c, float alpha, double step, float threshold) {
  return farm::TransferTable(
      [=](float x) { return farm::ColorAlpha{c, x > threshold ? alpha : 0.0f}; }, step);
}

farm::TransferTable gaussianTable(int curves, float sigma, float alpha, double step) {
  const auto tf = farm::GaussianTransfer::withDefaultColors(curves, sigma, alpha);
  return farm::TransferTable([&](float x) { return tf(x); }, step);
}

farm::PartialImage renderView(const farm::BrickVolume& v, const farm::TransferTable& tf, float azimuth, float zenith,
                              int size, farm::RenderSettings s, farm::RenderStats* stats) {
  farm::RenderStats local;
  const farm::Camera cam = farm::makeCamera({azimuth, zenith, 1}, v.info(), size, size);
  s.step = float(tf.step());
  return farm::render({&v}, cam, tf, s, stats ? *stats : local);
}

double rmse(const farm::PartialImage& a, const farm::PartialImage& b) {
  double sum = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const farm::RGBA p = a.get(x, y), q = b.get(x, y);
      sum += (p.r - q.r) * (p.r - q.r) + (p.g - q.g) * (p.g - q.g) + (p.b - q.b) * (p.b - q.b) + (p.a - q.a) * (p.a - q.a);
    }
  return std::sqrt(sum / (4.0 * a.width() * a.height()));
}

::testing::AssertionResult premultipliedValid(const farm::PartialImage& img) {
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const farm::RGBA p = img.get(x, y);
      const float c[4] = {p.r, p.g, p.b, p.a};
      for (float v : c)
        if (!std::isfinite(v)) return ::testing::AssertionFailure() << "non-finite value at " << x << "," << y;
      if (p.a < 0 || p.a > 1) return ::testing::AssertionFailure() << "alpha " << p.a << " at " << x << "," << y;
      for (int i = 0; i < 3; ++i)
        if (c[i] < 0 || c[i] > p.a)
          return ::testing::AssertionFailure() << "colour " << c[i] << " > alpha " << p.a << " at " << x << "," << y;
    }
  return ::testing::AssertionSuccess();
}

double meanAlpha(const farm::PartialImage& img) {
  double s = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) s += img.get(x, y).a;
  return s / (double(img.width()) * img.height());
}

farm::SceneSpec sceneLightAndClipping() {
  farm::SceneSpec scene;
  scene.light.kind = farm::LightKind::Scene;
  scene.light.direction = farm::normalize(farm::Vec3f{-1, 0.5f, -2});
  scene.light.color = {1, 0.8f, 0.6f};
  scene.light.intensity = 1.3f;
  scene.light.ambient = 0.1f, scene.light.diffuse = 0.8f, scene.light.specular = 0.5f, scene.light.shininess = 10.5f;
  scene.clipPlanes.push_back({{0.5f, 0.5f, 0.5f}, {1, 0.2f, 0}, farm::SceneCoordinates::Unit});
  scene.cutAways.push_back({{0.2f, 0.3f, 0.1f}, {0.6f, 0.7f, 0.5f}, farm::SceneCoordinates::Unit});
  return scene;
}

}  // namespace farmtest
