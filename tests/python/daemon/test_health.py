"""Per-strut link health: loss from the frame counter, frame age, reboots reset the count."""
import pytest
from tensegrity_base.link.health import StrutHealth


def test_loss_rate_counts_missing_frame_counters():
    h = StrutHealth(1)
    for c in range(1, 101):
        if c % 5 != 0:  # every fifth frame lost: 20 %
            h.frame(boot_id=7, counter=c, now=float(c))
    assert h.loss_rate == pytest.approx(0.2, abs=0.011)
    assert h.age_s(now=100.0) == pytest.approx(1.0)


def test_a_reboot_starts_the_count_again_and_no_frames_means_infinitely_old():
    h = StrutHealth(0)
    assert h.age_s() == float("inf") and h.loss_rate == 0.0
    h.frame(1, 1, now=0.0)
    h.frame(1, 50, now=1.0)
    assert h.loss_rate > 0.9
    h.frame(2, 1, now=2.0)
    h.frame(2, 2, now=2.1)
    assert h.loss_rate == 0.0 and h.boot_id == 2
    d = h.as_dict()
    assert d["strut"] == 0 and d["frames_ok"] == 2 and d["motor_without_heartbeat"] == 0
