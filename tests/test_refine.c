#include "test.h"
TEST_SUITE(refine) {}
