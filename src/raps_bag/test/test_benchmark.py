"""`raps bench --only bag`'s synthetic bag: written for every recorded topic and read back whole."""
from raps_bag.benchmark import benchmark_read
from raps_core import graph


def test_the_synthetic_bag_holds_every_recorded_topic_and_reads_back_every_step():
    figures = benchmark_read(n_steps=20)
    assert figures["steps_read"] == 20
    assert figures["messages"] == 20 * (len(graph.TOPICS) + 1)   # + /clock
    assert figures["series_keys"] > 0
