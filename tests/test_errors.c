#include "test.h"
TEST_SUITE(errors) {}
