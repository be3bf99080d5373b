#include "farm/job/scene_spec.h"

namespace farm {

const char* toString(SceneCoordinates c) {
  switch (c) {
    case SceneCoordinates::Index: return "index";
    case SceneCoordinates::World: return "world";
    case SceneCoordinates::Unit: return "unit";
  }
  return "?";
}

const char* toString(OverlayPosition p) {
  switch (p) {
    case OverlayPosition::UpperLeft: return "upper-left";
    case OverlayPosition::UpperCenter: return "upper-center";
    case OverlayPosition::UpperRight: return "upper-right";
    case OverlayPosition::LowerLeft: return "lower-left";
    case OverlayPosition::LowerCenter: return "lower-center";
    case OverlayPosition::LowerRight: return "lower-right";
  }
  return "?";
}

}  // namespace farm
