// The strut's event outbox (strut.h: FAULT, LOG and STEP_REACHED wait there; poll() sends one per
// pass). Control ticks that raise events faster than passes send them fill its 4 slots: a FAULT is
// never dropped for a LOG, every drop is counted (Strut::outbox_dropped()), and the base station
// hears of it (LOG 110 "outbox_overflow dropped=N") once the outbox has room (issue 19, bug 10).
// Events are raised here by feeding SET_TARGETS through handle_datagram() and running tick()
// directly, with no poll() between, as a strut stalled between its ticks and its sends would.
#include <string.h>

#include "one_strut_fixture.h"
#include "sil_rig.h"
#include "unity.h"

using namespace tg;

namespace {
const uint8_t kKey[32] = {0x42, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                          16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};

struct One : OneStrut {
    One() : OneStrut(kKey) {}
    // SET_TARGETS straight into the strut's frame handler (no poll).
    void targets_now(uint16_t a, uint16_t b)
    {
        targets(a, b);
        uint8_t buf[Datagram::kMaxDatagram];
        size_t n = rig.net.recv(buf, sizeof buf);
        TEST_ASSERT_TRUE(n > 0);
        rig.strut.handle_datagram(buf, n);
    }
    // One new LIMIT_CLAMPED FAULT: a clamped target, a tick, an in-range target, a tick.
    void raise_fault()
    {
        targets_now(50, 2000);  // 5 mm: below LEN_MIN, clamped
        rig.strut.tick();
        targets_now(2000, 2000);
        rig.strut.tick();
    }
    int logs_110() const
    {
        int k = 0;
        for (int i = 0; i < base.count(); ++i) {
            const tg_frame_t &f = base.frame(i);
            if (f.header.type == TG_MSG_LOG && f.msg.log.code == kLogOutboxOverflow) ++k;
        }
        return k;
    }
};
}  // namespace

void setUp(void) {}
void tearDown(void) {}

void test_overflow_is_counted_and_reported(void)
{
    One o;
    o.base.run_ms(100);
    o.base.clear();
    for (int i = 0; i < 5; ++i) o.raise_fault();
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(1, o.rig.strut.outbox_dropped(), "the fifth FAULT into a full outbox");
    o.base.run_ms(100);
    TEST_ASSERT_EQUAL_INT(4, o.base.count_type(TG_MSG_FAULT));
    TEST_ASSERT_EQUAL_INT_MESSAGE(1, o.logs_110(), "no outbox_overflow LOG reached the base station");
    int li = o.base.last(TG_MSG_LOG);
    TEST_ASSERT_TRUE(li >= 0);
    const tg_msg_log_t &log = o.base.frame(li).msg.log;
    TEST_ASSERT_EQUAL_INT(0, memcmp(log.text, "outbox_overflow dropped=1", log.text_len));
}

void test_a_fault_takes_a_queued_logs_slot(void)
{
    One o;
    o.base.run_ms(100);
    o.base.clear();
    for (int i = 0; i < 5; ++i) o.raise_fault();  // 4 queued, 1 dropped
    for (int i = 0; i < 4; ++i) o.rig.strut.poll();  // sends the 4; then the overflow LOG is queued
    for (int i = 0; i < 4; ++i) o.raise_fault();  // 3 join the LOG, the 4th takes the LOG's slot
    TEST_ASSERT_EQUAL_UINT32(2, o.rig.strut.outbox_dropped());
    o.base.run_ms(100);
    TEST_ASSERT_EQUAL_INT_MESSAGE(8, o.base.count_type(TG_MSG_FAULT), "a FAULT was dropped while a LOG was queued");
    TEST_ASSERT_EQUAL_INT(1, o.logs_110());
    const tg_msg_log_t &log = o.base.frame(o.base.last(TG_MSG_LOG)).msg.log;
    TEST_ASSERT_EQUAL_INT(0, memcmp(log.text, "outbox_overflow dropped=2", log.text_len));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_overflow_is_counted_and_reported);
    RUN_TEST(test_a_fault_takes_a_queued_logs_slot);
    return UNITY_END();
}
