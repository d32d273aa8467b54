/*
 * Offline stand-in for the Unity test framework (ThrowTheSwitch), for machines that cannot fetch
 * it. It implements the subset of Unity's API that our tests use, with the same names and the same
 * result lines ("file:line:test:PASS", "...:FAIL: message", and the closing "N Tests N Failures
 * N Ignored" / "OK" | "FAIL"), so the same test files run unchanged under `pio test -e native`,
 * where PlatformIO supplies the real Unity. Written here (rather than vendored) because the Unity
 * package is not installable on the offline build machines.
 *
 * Only use what is declared here in tests; anything else would compile under pio but not here.
 */
#ifndef TG_UNITY_OFFLINE_H
#define TG_UNITY_OFFLINE_H

#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>

#ifdef __cplusplus
extern "C" {
#endif

void setUp(void);
void tearDown(void);

void UnityBegin(const char *file);
int UnityEnd(void);
void UnityDefaultTestRun(void (*func)(void), const char *name, int line);
void UnityFail(const char *msg, int line) __attribute__((noreturn));
void UnityIgnore(const char *msg, int line) __attribute__((noreturn));
void UnityMessage(const char *msg, int line);
void UnityAssertInt(int64_t expected, int64_t actual, const char *msg, int line);
void UnityAssertUInt(uint64_t expected, uint64_t actual, const char *msg, int line, int hex);
void UnityAssertNotEqualInt(int64_t expected, int64_t actual, const char *msg, int line);
void UnityAssertIntWithin(uint64_t delta, int64_t expected, int64_t actual, const char *msg, int line);
void UnityAssertCompareInt(int64_t threshold, int64_t actual, int op, const char *msg, int line);
void UnityAssertFloatWithin(float delta, float expected, float actual, const char *msg, int line);
void UnityAssertCompareFloat(float threshold, float actual, int op, const char *msg, int line);
void UnityAssertMemory(const void *expected, const void *actual, size_t len, size_t n, const char *msg,
                       int line);
void UnityAssertString(const char *expected, const char *actual, const char *msg, int line);
void UnityAssertIntArray(const void *expected, const void *actual, size_t elem_size, int is_signed,
                         size_t n, const char *msg, int line);

#define UNITY_BEGIN() (UnityBegin(__FILE__), 0)
#define UNITY_END() UnityEnd()
#define RUN_TEST(func) UnityDefaultTestRun(func, #func, __LINE__)

/* comparison ops for UnityAssertCompare*: actual OP threshold */
#define UNITY_OP_GT 1
#define UNITY_OP_LT 2
#define UNITY_OP_GE 3
#define UNITY_OP_LE 4

#define TEST_PASS() return
#define TEST_FAIL_MESSAGE(msg) UnityFail((msg), __LINE__)
#define TEST_FAIL() UnityFail(NULL, __LINE__)
#define TEST_IGNORE_MESSAGE(msg) UnityIgnore((msg), __LINE__)
#define TEST_IGNORE() UnityIgnore(NULL, __LINE__)
#define TEST_MESSAGE(msg) UnityMessage((msg), __LINE__)

#define TEST_ASSERT_MESSAGE(c, msg) do { if (!(c)) UnityFail((msg) ? (msg) : "Expression Evaluated To FALSE", __LINE__); } while (0)
#define TEST_ASSERT(c) TEST_ASSERT_MESSAGE((c), "Expression Evaluated To FALSE")
#define TEST_ASSERT_TRUE(c) TEST_ASSERT_MESSAGE((c), "Expected TRUE Was FALSE")
#define TEST_ASSERT_FALSE(c) TEST_ASSERT_MESSAGE(!(c), "Expected FALSE Was TRUE")
#define TEST_ASSERT_TRUE_MESSAGE(c, msg) TEST_ASSERT_MESSAGE((c), (msg))
#define TEST_ASSERT_FALSE_MESSAGE(c, msg) TEST_ASSERT_MESSAGE(!(c), (msg))
#define TEST_ASSERT_NULL(p) TEST_ASSERT_MESSAGE((p) == NULL, "Expected NULL")
#define TEST_ASSERT_NOT_NULL(p) TEST_ASSERT_MESSAGE((p) != NULL, "Expected Non-NULL")

#define TEST_ASSERT_EQUAL_INT_MESSAGE(e, a, msg) UnityAssertInt((int64_t)(e), (int64_t)(a), (msg), __LINE__)
#define TEST_ASSERT_EQUAL_INT(e, a) TEST_ASSERT_EQUAL_INT_MESSAGE((e), (a), NULL)
#define TEST_ASSERT_EQUAL(e, a) TEST_ASSERT_EQUAL_INT((e), (a))
#define TEST_ASSERT_EQUAL_MESSAGE(e, a, msg) TEST_ASSERT_EQUAL_INT_MESSAGE((e), (a), (msg))
#define TEST_ASSERT_EQUAL_INT8(e, a) TEST_ASSERT_EQUAL_INT((int8_t)(e), (int8_t)(a))
#define TEST_ASSERT_EQUAL_INT16(e, a) TEST_ASSERT_EQUAL_INT((int16_t)(e), (int16_t)(a))
#define TEST_ASSERT_EQUAL_INT32(e, a) TEST_ASSERT_EQUAL_INT((int32_t)(e), (int32_t)(a))
#define TEST_ASSERT_EQUAL_UINT_MESSAGE(e, a, msg) UnityAssertUInt((uint64_t)(e), (uint64_t)(a), (msg), __LINE__, 0)
#define TEST_ASSERT_EQUAL_UINT(e, a) TEST_ASSERT_EQUAL_UINT_MESSAGE((e), (a), NULL)
#define TEST_ASSERT_EQUAL_UINT8(e, a) TEST_ASSERT_EQUAL_UINT((uint8_t)(e), (uint8_t)(a))
#define TEST_ASSERT_EQUAL_UINT16(e, a) TEST_ASSERT_EQUAL_UINT((uint16_t)(e), (uint16_t)(a))
#define TEST_ASSERT_EQUAL_UINT32(e, a) TEST_ASSERT_EQUAL_UINT((uint32_t)(e), (uint32_t)(a))
#define TEST_ASSERT_EQUAL_UINT8_MESSAGE(e, a, msg) TEST_ASSERT_EQUAL_UINT_MESSAGE((uint8_t)(e), (uint8_t)(a), (msg))
#define TEST_ASSERT_EQUAL_UINT16_MESSAGE(e, a, msg) TEST_ASSERT_EQUAL_UINT_MESSAGE((uint16_t)(e), (uint16_t)(a), (msg))
#define TEST_ASSERT_EQUAL_UINT32_MESSAGE(e, a, msg) TEST_ASSERT_EQUAL_UINT_MESSAGE((uint32_t)(e), (uint32_t)(a), (msg))
#define TEST_ASSERT_EQUAL_HEX8(e, a) UnityAssertUInt((uint8_t)(e), (uint8_t)(a), NULL, __LINE__, 1)
#define TEST_ASSERT_EQUAL_HEX16(e, a) UnityAssertUInt((uint16_t)(e), (uint16_t)(a), NULL, __LINE__, 1)
#define TEST_ASSERT_EQUAL_HEX32(e, a) UnityAssertUInt((uint32_t)(e), (uint32_t)(a), NULL, __LINE__, 1)
#define TEST_ASSERT_NOT_EQUAL(e, a) UnityAssertNotEqualInt((int64_t)(e), (int64_t)(a), NULL, __LINE__)
#define TEST_ASSERT_NOT_EQUAL_INT(e, a) TEST_ASSERT_NOT_EQUAL((e), (a))

#define TEST_ASSERT_INT_WITHIN_MESSAGE(d, e, a, msg) UnityAssertIntWithin((uint64_t)(d), (int64_t)(e), (int64_t)(a), (msg), __LINE__)
#define TEST_ASSERT_INT_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN_MESSAGE((d), (e), (a), NULL)
#define TEST_ASSERT_INT32_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN((d), (e), (a))
#define TEST_ASSERT_UINT_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN((d), (e), (a))
#define TEST_ASSERT_UINT32_WITHIN(d, e, a) TEST_ASSERT_INT_WITHIN((d), (e), (a))

#define TEST_ASSERT_GREATER_THAN_MESSAGE(t, a, msg) UnityAssertCompareInt((int64_t)(t), (int64_t)(a), UNITY_OP_GT, (msg), __LINE__)
#define TEST_ASSERT_GREATER_THAN(t, a) TEST_ASSERT_GREATER_THAN_MESSAGE((t), (a), NULL)
#define TEST_ASSERT_GREATER_THAN_INT(t, a) TEST_ASSERT_GREATER_THAN((t), (a))
#define TEST_ASSERT_GREATER_THAN_UINT32(t, a) TEST_ASSERT_GREATER_THAN((t), (a))
#define TEST_ASSERT_LESS_THAN_MESSAGE(t, a, msg) UnityAssertCompareInt((int64_t)(t), (int64_t)(a), UNITY_OP_LT, (msg), __LINE__)
#define TEST_ASSERT_LESS_THAN(t, a) TEST_ASSERT_LESS_THAN_MESSAGE((t), (a), NULL)
#define TEST_ASSERT_LESS_THAN_INT(t, a) TEST_ASSERT_LESS_THAN((t), (a))
#define TEST_ASSERT_LESS_THAN_UINT32(t, a) TEST_ASSERT_LESS_THAN((t), (a))
#define TEST_ASSERT_GREATER_OR_EQUAL_MESSAGE(t, a, msg) UnityAssertCompareInt((int64_t)(t), (int64_t)(a), UNITY_OP_GE, (msg), __LINE__)
#define TEST_ASSERT_GREATER_OR_EQUAL(t, a) TEST_ASSERT_GREATER_OR_EQUAL_MESSAGE((t), (a), NULL)
#define TEST_ASSERT_GREATER_OR_EQUAL_INT(t, a) TEST_ASSERT_GREATER_OR_EQUAL((t), (a))
#define TEST_ASSERT_GREATER_OR_EQUAL_UINT32(t, a) TEST_ASSERT_GREATER_OR_EQUAL((t), (a))
#define TEST_ASSERT_LESS_OR_EQUAL_MESSAGE(t, a, msg) UnityAssertCompareInt((int64_t)(t), (int64_t)(a), UNITY_OP_LE, (msg), __LINE__)
#define TEST_ASSERT_LESS_OR_EQUAL(t, a) TEST_ASSERT_LESS_OR_EQUAL_MESSAGE((t), (a), NULL)
#define TEST_ASSERT_LESS_OR_EQUAL_INT(t, a) TEST_ASSERT_LESS_OR_EQUAL((t), (a))
#define TEST_ASSERT_LESS_OR_EQUAL_UINT32(t, a) TEST_ASSERT_LESS_OR_EQUAL((t), (a))

#define TEST_ASSERT_FLOAT_WITHIN_MESSAGE(d, e, a, msg) UnityAssertFloatWithin((float)(d), (float)(e), (float)(a), (msg), __LINE__)
#define TEST_ASSERT_FLOAT_WITHIN(d, e, a) TEST_ASSERT_FLOAT_WITHIN_MESSAGE((d), (e), (a), NULL)
/* Unity's default float tolerance: 0.00001 relative to the expected value. */
#define TEST_ASSERT_EQUAL_FLOAT(e, a) UnityAssertFloatWithin((float)(e) * 0.00001f, (float)(e), (float)(a), NULL, __LINE__)
#define TEST_ASSERT_GREATER_THAN_FLOAT(t, a) UnityAssertCompareFloat((float)(t), (float)(a), UNITY_OP_GT, NULL, __LINE__)
#define TEST_ASSERT_LESS_THAN_FLOAT(t, a) UnityAssertCompareFloat((float)(t), (float)(a), UNITY_OP_LT, NULL, __LINE__)

#define TEST_ASSERT_EQUAL_MEMORY_MESSAGE(e, a, len, msg) UnityAssertMemory((e), (a), (len), 1, (msg), __LINE__)
#define TEST_ASSERT_EQUAL_MEMORY(e, a, len) TEST_ASSERT_EQUAL_MEMORY_MESSAGE((e), (a), (len), NULL)
#define TEST_ASSERT_EQUAL_STRING_MESSAGE(e, a, msg) UnityAssertString((e), (a), (msg), __LINE__)
#define TEST_ASSERT_EQUAL_STRING(e, a) TEST_ASSERT_EQUAL_STRING_MESSAGE((e), (a), NULL)
#define TEST_ASSERT_EQUAL_UINT8_ARRAY(e, a, n) UnityAssertIntArray((e), (a), sizeof(uint8_t), 0, (n), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_UINT16_ARRAY(e, a, n) UnityAssertIntArray((e), (a), sizeof(uint16_t), 0, (n), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_UINT32_ARRAY(e, a, n) UnityAssertIntArray((e), (a), sizeof(uint32_t), 0, (n), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_INT16_ARRAY(e, a, n) UnityAssertIntArray((e), (a), sizeof(int16_t), 1, (n), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_INT32_ARRAY(e, a, n) UnityAssertIntArray((e), (a), sizeof(int32_t), 1, (n), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_INT_ARRAY(e, a, n) UnityAssertIntArray((e), (a), sizeof(int), 1, (n), NULL, __LINE__)
#define TEST_ASSERT_EQUAL_HEX8_ARRAY(e, a, n) TEST_ASSERT_EQUAL_UINT8_ARRAY((e), (a), (n))

#ifdef __cplusplus
}
#endif
#endif /* TG_UNITY_OFFLINE_H */
