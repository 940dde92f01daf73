#include "facebooth/deform/deformer.hpp"
#include "facebooth/deform/quality.hpp"

#include <gtest/gtest.h>

TEST(Deform, Placeholder) { SUCCEED(); }
