// Which lights a point can see, by shadow rays: the measure behind "how occluded is this scene" (the
// share of lights visible from a camera, docs/BENCHMARKS.md) and the building tests.
#pragma once

#include <cstdint>
#include <vector>

#include "accel/accel.h"
#include "core/math.h"
#include "scene/scene.h"

namespace candela {

// For each light of the scene, 1 when at least one of the shadow rays from `p` to it is unblocked:
// point and spot lights get one ray to their position, area lights `area_samples` rays to
// low-discrepancy points over their area. Geometric visibility only: emission direction and spot cones
// are ignored. Deterministic; runs in parallel over the lights.
std::vector<uint8_t> unoccluded_lights(const Scene& scene, const Accel& accel, const Vec3f& p, int area_samples = 16);

}  // namespace candela
