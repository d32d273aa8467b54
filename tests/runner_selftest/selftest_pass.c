/* Offline runner self-test: every assertion here holds, so the program must exit 0. */
#include "unity.h"

#include <stdint.h>

static int set_up_calls;
void setUp(void) { set_up_calls++; }
void tearDown(void) {}

static void test_integers_and_ranges(void) {
  TEST_ASSERT_EQUAL_INT(42, 40 + 2);
  TEST_ASSERT_EQUAL_UINT16(0xFFFFu, (uint16_t)-1);
  TEST_ASSERT_INT_WITHIN(2, 10, 11);
  TEST_ASSERT_GREATER_THAN(3, 4);
  TEST_ASSERT_LESS_OR_EQUAL(4, 4);
  TEST_ASSERT_NOT_EQUAL(1, 2);
}

static void test_floats_memory_strings(void) {
  const uint8_t a[3] = {1, 2, 3}, b[3] = {1, 2, 3};
  TEST_ASSERT_FLOAT_WITHIN(0.01f, 1.0f, 1.005f);
  TEST_ASSERT_EQUAL_MEMORY(a, b, sizeof a);
  TEST_ASSERT_EQUAL_UINT8_ARRAY(a, b, 3);
  TEST_ASSERT_EQUAL_STRING("abc", "abc");
  TEST_ASSERT_TRUE(set_up_calls >= 2);
}

static void test_ignored_is_not_a_failure(void) { TEST_IGNORE_MESSAGE("ignored on purpose"); }

int main(void) {
  UNITY_BEGIN();
  RUN_TEST(test_integers_and_ranges);
  RUN_TEST(test_floats_memory_strings);
  RUN_TEST(test_ignored_is_not_a_failure);
  return UNITY_END();
}
