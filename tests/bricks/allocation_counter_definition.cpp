// The counting operator new of test_bricks (tests/support/allocation_counter.hpp): defined here,
// in a file of its own, so that no test file depends on another's includes — each compiles alone
// (LIDARLOC_UNITY_BUILD=OFF), and in a unity batch this file sorts first, before any plain
// include of the header (whose #pragma once would otherwise skip the definition).
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"
