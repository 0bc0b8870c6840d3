"""LatestPublisher: publishes off the caller's thread, the newest value last, never queues."""
import threading

from pndmp_ros._logic.latest import LatestPublisher


def test_publishes_on_its_own_thread_and_flushes():
    seen = []
    pub = LatestPublisher(lambda v: seen.append((v, threading.current_thread().name)),
                          name="t-latest")
    pub.submit(1)
    assert pub.flush(timeout=5)
    assert seen == [(1, "t-latest")]
    pub.close()
    pub.submit(2)                      # after close: dropped
    assert seen == [(1, "t-latest")]


def test_a_waiting_value_is_replaced_by_a_newer_one():
    gate = threading.Event()
    seen = []

    def slow(value):
        gate.wait(5)
        seen.append(value)

    pub = LatestPublisher(slow)
    pub.submit("a")                    # taken by the thread, blocked in slow()
    deadline = threading.Event()
    while not pub._busy and not deadline.wait(0.001):
        pass
    for value in "bcd":
        pub.submit(value)              # b and c are replaced while they wait
    gate.set()
    assert pub.flush(timeout=5)
    assert seen == ["a", "d"] and pub.dropped == 2 and pub.published == 2
    pub.close()


def test_an_exception_in_publish_is_logged_and_the_thread_goes_on(caplog):
    calls = []

    def publish(value):
        calls.append(value)
        if value == 1:
            raise RuntimeError("context invalid")

    pub = LatestPublisher(publish)
    with caplog.at_level("WARNING"):
        pub.submit(1)
        assert pub.flush(timeout=5)
    pub.submit(2)
    assert pub.flush(timeout=5)
    assert calls == [1, 2] and "publish failed, value dropped" in caplog.text
    pub.close()


def test_values_nobody_wants_are_held_and_the_newest_is_republished_on_demand():
    seen = []
    listeners = [0]
    pub = LatestPublisher(seen.append, wanted=lambda: listeners[0] > 0)
    pub.republish()                    # nothing submitted yet: no-op
    for value in (1, 2, 3):
        pub.submit(value)
        assert pub.flush(timeout=5)
    assert seen == [] and pub.held == 3 and pub.latest == 3
    listeners[0] = 1                   # a subscriber joins
    pub.republish()
    assert pub.flush(timeout=5)
    assert seen == [3]
    pub.submit(4)
    assert pub.flush(timeout=5)
    assert seen == [3, 4] and pub.published == 2 and pub.held == 3
    pub.close()
    pub.republish()                    # after close: nothing
    assert seen == [3, 4]
