// Internal: the factories behind make_projector (projector.cpp). Each throws Unavailable with
// the reason when its backend cannot run here.
#pragma once

#include <memory>

#include "partgrasp/engine/projector.hpp"

namespace partgrasp::detail {

std::unique_ptr<Projector> make_cpu_projector();
std::unique_ptr<Projector> make_embree_projector();
std::unique_ptr<Projector> make_egl_projector();

}  // namespace partgrasp::detail
