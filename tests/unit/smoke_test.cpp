#include <gtest/gtest.h>

#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"

TEST(Smoke, RendersKuhnBox) {
  auto m = tetvr::generateKuhnBox(2, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}, 1.0, {0, 0, 0});
  tetvr::RenderOptions o;
  o.width = o.height = 32;
  tetvr::Renderer r(m, o);
  auto tf = tetvr::defaultTransferFunction(0, 2, 1.7);
  auto img = r.render(tetvr::presetCamera("+z", m.bounds(), true), tf);
  EXPECT_GT(img.pixel(16, 16)[3], 0.0f);
}
