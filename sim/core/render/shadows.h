#pragma once
// Shadow rays of a band of tiles, traced in full packets. Internal to sim/core/render.
//
// Thread safety: ShadowBand may run concurrently for different bands.

#include <embree3/rtcore.h>

#include <array>
#include <cstdint>
#include <vector>

#include "sim/core/render/frame.h"
#include "sim/core/render/lanes.h"

namespace cell::sim::internal {

/// lit[l * n_tiles + t][k] = 1 when light l reaches lane k of tile t. One occlusion ray per
/// light for each surface patch of a tile (lanes of one object within 5 mm and 26° of the
/// traced lane share its answer), so one to a few rays per 4x4 pixels; entries of lights that
/// cast no shadows are left untouched.
void ShadowBand(const FrameInput& in, const std::vector<Lanes>& tiles, int n_tiles, F16* lit,
                std::vector<std::array<int8_t, kLanes>>& source);

}  // namespace cell::sim::internal
