/* Offline stand-in for Unity: see unity.h. Prints Unity's result format. */
#include "unity.h"

#include <stdio.h>
#include <string.h>

static struct {
  const char *file;
  const char *test;
  int test_line;
  unsigned tests, failures, ignored;
  jmp_buf abort_frame;
} U;

__attribute__((weak)) void setUp(void) {}
__attribute__((weak)) void tearDown(void) {}

void UnityBegin(const char *file) {
  const char *slash = strrchr(file, '/');
  U.file = slash ? slash + 1 : file;
  U.tests = U.failures = U.ignored = 0;
}

int UnityEnd(void) {
  printf("\n-----------------------\n%u Tests %u Failures %u Ignored \n%s\n", U.tests, U.failures,
         U.ignored, U.failures == 0 ? "OK" : "FAIL");
  fflush(stdout);
  return (int)U.failures;
}

/* Runs f with U.abort_frame armed: returns 0 when f returned, 1 after a failure, 2 after an ignore. */
static int protected_call(void (*f)(void)) {
  int r = setjmp(U.abort_frame);
  if (r == 0) f();
  return r;
}

void UnityDefaultTestRun(void (*func)(void), const char *name, int line) {
  U.test = name;
  U.test_line = line;
  U.tests++;
  int outcome = protected_call(setUp);
  if (outcome == 0) outcome = protected_call(func);
  int td = protected_call(tearDown); /* tearDown runs after a failure too, as in Unity */
  if (outcome == 0) outcome = td;
  if (outcome == 0) printf("%s:%d:%s:PASS\n", U.file, line, name);
  fflush(stdout);
}

static void fail_line(int line, const char *detail, const char *msg) {
  printf("%s:%d:%s:FAIL", U.file, line, U.test);
  if (detail && *detail) printf(": %s", detail);
  if (msg && *msg) printf(": %s", msg);
  printf("\n");
}

void UnityFail(const char *msg, int line) {
  U.failures++;
  fail_line(line, msg, NULL);
  longjmp(U.abort_frame, 1);
}

void UnityIgnore(const char *msg, int line) {
  U.ignored++;
  printf("%s:%d:%s:IGNORE", U.file, line, U.test);
  if (msg) printf(": %s", msg);
  printf("\n");
  longjmp(U.abort_frame, 2);
}

void UnityMessage(const char *msg, int line) {
  printf("%s:%d:%s:INFO: %s\n", U.file, line, U.test ? U.test : "", msg ? msg : "");
}

static void fail_with(int line, const char *detail, const char *msg) {
  U.failures++;
  fail_line(line, detail, msg);
  longjmp(U.abort_frame, 1);
}

void UnityAssertInt(int64_t expected, int64_t actual, const char *msg, int line) {
  if (expected == actual) return;
  char buf[96];
  snprintf(buf, sizeof buf, "Expected %lld Was %lld", (long long)expected, (long long)actual);
  fail_with(line, buf, msg);
}

void UnityAssertUInt(uint64_t expected, uint64_t actual, const char *msg, int line, int hex) {
  if (expected == actual) return;
  char buf[96];
  if (hex)
    snprintf(buf, sizeof buf, "Expected 0x%llX Was 0x%llX", (unsigned long long)expected,
             (unsigned long long)actual);
  else
    snprintf(buf, sizeof buf, "Expected %llu Was %llu", (unsigned long long)expected,
             (unsigned long long)actual);
  fail_with(line, buf, msg);
}

void UnityAssertNotEqualInt(int64_t expected, int64_t actual, const char *msg, int line) {
  if (expected != actual) return;
  char buf[96];
  snprintf(buf, sizeof buf, "Expected Not-Equal to %lld", (long long)expected);
  fail_with(line, buf, msg);
}

void UnityAssertIntWithin(uint64_t delta, int64_t expected, int64_t actual, const char *msg, int line) {
  uint64_t diff = expected > actual ? (uint64_t)(expected - actual) : (uint64_t)(actual - expected);
  if (diff <= delta) return;
  char buf[128];
  snprintf(buf, sizeof buf, "Values Not Within Delta %llu Expected %lld Was %lld",
           (unsigned long long)delta, (long long)expected, (long long)actual);
  fail_with(line, buf, msg);
}

static int compare_ok(double threshold, double actual, int op) {
  switch (op) {
    case UNITY_OP_GT: return actual > threshold;
    case UNITY_OP_LT: return actual < threshold;
    case UNITY_OP_GE: return actual >= threshold;
    default: return actual <= threshold;
  }
}

static const char *op_words(int op) {
  switch (op) {
    case UNITY_OP_GT: return "greater than";
    case UNITY_OP_LT: return "less than";
    case UNITY_OP_GE: return "greater or equal to";
    default: return "less or equal to";
  }
}

void UnityAssertCompareInt(int64_t threshold, int64_t actual, int op, const char *msg, int line) {
  if (compare_ok((double)threshold, (double)actual, op)) return;
  char buf[128];
  snprintf(buf, sizeof buf, "Expected %s %lld Was %lld", op_words(op), (long long)threshold,
           (long long)actual);
  fail_with(line, buf, msg);
}

void UnityAssertFloatWithin(float delta, float expected, float actual, const char *msg, int line) {
  float diff = expected > actual ? expected - actual : actual - expected;
  if (delta < 0.0f) delta = -delta;
  if (diff <= delta && actual == actual) return; /* actual == actual rejects NaN */
  char buf[128];
  snprintf(buf, sizeof buf, "Values Not Within Delta %g Expected %g Was %g", (double)delta,
           (double)expected, (double)actual);
  fail_with(line, buf, msg);
}

void UnityAssertCompareFloat(float threshold, float actual, int op, const char *msg, int line) {
  if (compare_ok((double)threshold, (double)actual, op)) return;
  char buf[128];
  snprintf(buf, sizeof buf, "Expected %s %g Was %g", op_words(op), (double)threshold, (double)actual);
  fail_with(line, buf, msg);
}

void UnityAssertMemory(const void *expected, const void *actual, size_t len, size_t n, const char *msg,
                       int line) {
  if (!expected || !actual) fail_with(line, "Expected Non-NULL", msg);
  if (memcmp(expected, actual, len * n) == 0) return;
  const unsigned char *e = expected, *a = actual;
  size_t i = 0;
  while (i < len * n && e[i] == a[i]) i++;
  char buf[128];
  snprintf(buf, sizeof buf, "Memory Mismatch. Byte %zu Expected 0x%02X Was 0x%02X", i, e[i], a[i]);
  fail_with(line, buf, msg);
}

void UnityAssertString(const char *expected, const char *actual, const char *msg, int line) {
  if (expected && actual && strcmp(expected, actual) == 0) return;
  if (!expected && !actual) return;
  char buf[256];
  snprintf(buf, sizeof buf, "Expected '%s' Was '%s'", expected ? expected : "NULL",
           actual ? actual : "NULL");
  fail_with(line, buf, msg);
}

static int64_t read_elem(const void *base, size_t i, size_t size, int is_signed) {
  const unsigned char *p = (const unsigned char *)base + i * size;
  switch (size) {
    case 1: { uint8_t v; memcpy(&v, p, 1); return is_signed ? (int8_t)v : v; }
    case 2: { uint16_t v; memcpy(&v, p, 2); return is_signed ? (int16_t)v : v; }
    case 4: { uint32_t v; memcpy(&v, p, 4); return is_signed ? (int64_t)(int32_t)v : (int64_t)v; }
    default: { int64_t v; memcpy(&v, p, 8); return v; }
  }
}

void UnityAssertIntArray(const void *expected, const void *actual, size_t elem_size, int is_signed,
                         size_t n, const char *msg, int line) {
  if (!expected || !actual) fail_with(line, "Expected Non-NULL", msg);
  for (size_t i = 0; i < n; i++) {
    int64_t e = read_elem(expected, i, elem_size, is_signed);
    int64_t a = read_elem(actual, i, elem_size, is_signed);
    if (e != a) {
      char buf[128];
      snprintf(buf, sizeof buf, "Element %zu Expected %lld Was %lld", i, (long long)e, (long long)a);
      fail_with(line, buf, msg);
    }
  }
}
