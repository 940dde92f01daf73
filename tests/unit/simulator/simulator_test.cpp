// placeholder while the scan test is explored
#include <gtest/gtest.h>
