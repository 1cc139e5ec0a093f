#include <gtest/gtest.h>
#include "partgrasp/engine/camera.hpp"
TEST(Camera, Placeholder) { SUCCEED(); }
