"""How long the base waits before a silent strut counts as gone, how it stops the others, and how
far ahead a STEP_ADVANCE's start time lies (dispatch.stop, dispatch.execute; issue 20 items 2-3)."""
import pytest
from tensegrity_base.dispatch.execute import advance_lead_s
from tensegrity_base.dispatch.stop import silence_limit_s, stop_survivors
from tensegrity_base.link.common import LinkError
from tensegrity_base.link.health import StrutHealth


def _health(loss: float) -> StrutHealth:
    h = StrutHealth(0)
    h.boot_id, h.first_counter, h.last_counter = 1, 1, 1000
    h.frames_ok = round(1000 * (1 - loss))
    return h


@pytest.mark.parametrize("loss, frames", [(0.0, 3), (0.01, 3), (0.05, 4), (0.2, 8)])
def test_silence_limit_is_three_frames_on_a_clean_link_and_grows_with_loss(loss, frames):
    limit = silence_limit_s(_health(loss))
    assert limit == pytest.approx((frames + 0.5) * 0.05)
    assert loss ** frames <= 1e-5 or frames == 3  # a chance silence that long is rarer than 1e-5 per frame
    assert silence_limit_s(_health(0.0)) + 0.1 <= 0.3  # leaves time to stop the others within 300 ms


class FakeLink:
    """Records commands; the struts in `deaf` never acknowledge."""

    def __init__(self, deaf=(), loss=0.0, health=None, rtt=0.0):
        self.deaf, self.sent, self.loss, self.retry_s, self.recent_rtt_s = set(deaf), [], loss, 0.05, rtt
        self.health = health or {}

    def command(self, struts, type_, message, timeout_s=1.5, raise_on_nack=True, watch=None):
        self.sent.append((type_, sorted(struts)))
        missing = sorted(set(struts) & self.deaf)
        if missing:
            err = LinkError(f"strut {missing} did not acknowledge {type_}")
            err.struts = missing
            raise err
        return {}

    def estop(self, struts=None, reason=0, timeout_s=0.5):
        self.sent.append(("ESTOP", sorted(struts)))
        return sorted(set(struts) & self.deaf)


def test_survivors_are_disarmed_and_an_unacknowledged_one_gets_an_estop():
    link = FakeLink()
    assert stop_survivors(link, [0, 2]) == {"disarmed": [0, 2], "estopped": [], "unacknowledged": []}
    assert link.sent == [("DISARM", [0, 2])]
    link = FakeLink(deaf=[2])
    out = stop_survivors(link, [0, 2])
    assert out == {"disarmed": [0], "estopped": [2], "unacknowledged": [2]}
    assert link.sent == [("DISARM", [0, 2]), ("ESTOP", [2])]


@pytest.mark.parametrize("loss, lead", [(0.0, 0.02), (0.05, 0.12), (0.2, 0.22)])
def test_step_advance_lead_covers_the_retries_the_loss_needs(loss, lead):
    assert advance_lead_s(FakeLink(loss=loss)) == pytest.approx(lead)
    # a strut's measured loss counts as much as the link's own setting
    assert advance_lead_s(FakeLink(health={1: _health(loss)})) == pytest.approx(lead, abs=1e-9)


def test_step_advance_lead_adds_the_links_round_trip():
    assert advance_lead_s(FakeLink(loss=0.2, rtt=0.09)) == pytest.approx(0.22 + 0.09)
    assert advance_lead_s(FakeLink(rtt=5.0)) == pytest.approx(0.02 + 0.3)  # capped: the struts refuse > 1 s
