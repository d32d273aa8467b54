"""The injected clock (tensegrity_base.clock): a stepped clock moves only when its owner advances
it; the owner's wait_idle() returns once every member thread sleeps past the current time, and the
drivers run before any sleeper wakes."""
import threading
import time

import pytest
from tensegrity_base.clock import MonotonicClock, SteppedClock


def test_a_stepped_sleep_wakes_only_when_the_owner_has_advanced_past_it():
    clock = SteppedClock()
    woke = []

    def member():
        clock.join()
        clock.sleep(0.05)
        woke.append(clock.now())
        clock.leave()

    t = threading.Thread(target=member)
    t.start()
    assert clock.wait_idle(wall_timeout_s=5.0)
    for step in range(1, 10):
        clock.advance_to(step * 0.01)
        assert clock.wait_idle(wall_timeout_s=5.0)
        if woke:
            break
    t.join(5.0)
    assert woke == [pytest.approx(0.05)], "it wakes at the first step at or after its wake-up time"


def test_drivers_run_before_the_sleepers_wake_and_a_busy_member_holds_the_owner():
    clock = SteppedClock()
    order = []
    clock.drivers.append(lambda: order.append(("driver", clock.now())))
    go = threading.Event()

    def member():
        clock.join()
        clock.sleep(0.01)
        order.append(("member", clock.now()))
        go.wait(5.0)  # busy (not asleep): the owner must wait for it
        clock.sleep(1.0)
        clock.leave()

    t = threading.Thread(target=member)
    t.start()
    assert clock.wait_idle(5.0)
    clock.advance_to(0.01)
    assert not clock.wait_idle(wall_timeout_s=0.2), "the member is working: not idle"
    go.set()
    assert clock.wait_idle(5.0)
    assert order == [("driver", 0.01), ("member", 0.01)]
    clock.advance_to(2.0)
    t.join(5.0)


def test_time_never_goes_back_and_an_unadvanced_sleep_says_so():
    clock = SteppedClock(start=1.0, wall_timeout_s=0.1)
    clock.advance_to(0.5)
    assert clock.now() == 1.0
    with pytest.raises(ValueError, match="cannot go back"):
        clock.advance(-0.1)
    with pytest.raises(TimeoutError, match="stuck at 1.000 s"):
        clock.sleep(0.01)
    auto = SteppedClock(auto_advance=True)
    auto.sleep(0.25)
    assert auto.now() == 0.25
    assert MonotonicClock().now() > 0


def test_an_owner_that_fails_wakes_its_sleepers_with_the_reason_at_once():
    clock = SteppedClock(wall_timeout_s=30.0)
    got: list[BaseException] = []

    def sleeper():
        try:
            clock.sleep(1.0)
        except RuntimeError as exc:
            got.append(exc)
    t = threading.Thread(target=sleeper)
    t.start()
    t0 = time.monotonic()
    clock.fail("strut 1 hung")
    t.join(timeout=5.0)
    assert got and "strut 1 hung" in str(got[0])
    assert time.monotonic() - t0 < 2.0  # not the 30 s wall-clock timeout
    with pytest.raises(RuntimeError, match="strut 1 hung"):
        clock.sleep(0.1)
