/* Offline runner self-test: two of these tests fail on purpose. The checker requires a non-zero
   exit, a FAIL line for each failing test naming it, PASS for the rest, and the right summary. */
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static int reached_after_failure;

static void test_passes(void) { TEST_ASSERT_EQUAL_INT(1, 1); }

static void test_int_mismatch_fails(void) {
  TEST_ASSERT_EQUAL_INT(1, 2);
  reached_after_failure = 1; /* a failed assertion must end the test here */
}

static void test_float_outside_delta_fails(void) { TEST_ASSERT_FLOAT_WITHIN(0.1f, 1.0f, 1.5f); }

static void test_failure_stopped_previous_test(void) { TEST_ASSERT_EQUAL_INT(0, reached_after_failure); }

int main(void) {
  UNITY_BEGIN();
  RUN_TEST(test_passes);
  RUN_TEST(test_int_mismatch_fails);
  RUN_TEST(test_float_outside_delta_fails);
  RUN_TEST(test_failure_stopped_previous_test);
  return UNITY_END();
}
