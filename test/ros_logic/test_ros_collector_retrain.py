"""The collector's "retrain failed, model unchanged": a failed retrain leaves the saved model
file, the published model, the store's model record and the warm-start state as they were."""
import os

from ros_helpers import demo, path_msg

from pndmp_ros._logic import DemoCollectorCore

PARAMS = dict(n_components=2, negative_weight=0.5, random_state=0)


def _models(published):
    """The messages published on ``model`` (the collector also publishes markers)."""
    return [msg for name, msg in published if name == "model"]


def _collector(store, factory, published, model_path, **kw):
    """A collector whose published models (the ``model`` endpoint only) go to ``published``."""
    def publish(name, msg):
        if name == "model":          # markers are republished on every change of the store
            published.append((name, msg))

    return DemoCollectorCore(store, model_path=model_path, factory=factory, publish=publish,
                             model_params=kw.pop("model_params", PARAMS), **kw)


def _add_positives(collector, factory, n=3):
    for k in range(n):
        t, p = demo(k, n=60)
        assert collector.on_demonstration(path_msg(factory, t, p, stamp=10.0 + k)).ok
        assert collector.label(True).ok


def test_failed_retrain_keeps_the_last_good_model_everywhere(store, factory, tmp_path, published):
    path = tmp_path / "data" / "model.json"
    c = _collector(store, factory, published, path)
    told = []
    c.model_listeners.append(told.append)
    try:
        _add_positives(c, factory)
        first = c.retrain()
        assert first.ok and "fresh fit" in first.message, first.message
        saved = path.read_bytes()
        record = store.latest_model()
        assert len(_models(published)) == len(told) == 1
        # A positive whose clock runs backwards arrives through the store (as an import
        # by `pndmp store import` would), not through the validated topic.
        t, p = demo(7, n=60)
        bad = store.add(p, t[::-1], frame_id="world", source="operator", label="positive")
        reply = c.retrain()
        assert not reply.ok
        assert reply.message.startswith("retrain failed, model unchanged: ")
        assert "times must increase strictly" in reply.message
        assert path.read_bytes() == saved                      # the file
        assert [f for f in os.listdir(path.parent) if f.startswith(".tmp-")] == []
        assert store.latest_model() == record                  # the store's record
        assert len(_models(published)) == len(told) == 1       # nothing published
        # still serving, and the next retrain warm-starts from the last good model
        assert c.on_demonstration(path_msg(factory, *demo(4, n=60), stamp=20.0)).ok
        assert c.label(True).ok
        store.set_label(bad, None)
        again = c.retrain()
        assert again.ok and "warm start, +1 positives, +0 negatives" in again.message, \
            again.message
        assert len(_models(published)) == len(told) == 2
    finally:
        c.shutdown()


def test_failed_first_fit_writes_and_publishes_nothing(store, factory, tmp_path, published):
    path = tmp_path / "data" / "model.json"
    c = _collector(store, factory, published, path,
                   model_params=dict(PARAMS, n_components=0))
    try:
        _add_positives(c, factory, n=2)
        reply = c.retrain()
    finally:
        c.shutdown()
    assert not reply.ok and reply.message.startswith("retrain failed, model unchanged: ")
    assert "n_components" in reply.message
    assert not path.exists() and store.latest_model() is None and _models(published) == []


def test_unwritable_model_folder_fails_the_retrain(store, factory, tmp_path, published):
    (tmp_path / "not-a-folder").write_text("a file where the model's folder should be")
    path = tmp_path / "not-a-folder" / "model.json"
    c = _collector(store, factory, published, path)
    try:
        _add_positives(c, factory, n=2)
        reply = c.retrain()
    finally:
        c.shutdown()
    assert not reply.ok and reply.message.startswith("retrain failed, model unchanged: ")
    assert "not-a-folder" in reply.message
    assert store.latest_model() is None and _models(published) == []
    assert (tmp_path / "not-a-folder").read_text().startswith("a file")


def test_the_node_fits_what_the_obstacles_benchmark_measures_for_the_target_loop(
        store, factory, tmp_path):
    """The collector with the node's default parameters fits the model that ``pndmp
    experiment obstacles`` measures as "PNDMP target": its settings (TARGET_MODEL_SETTINGS)
    plus what the DAgger loop sets before refitting; only the task's own numbers differ."""
    from pndmp_core.dagger import TargetLoopSettings
    from pndmp_core.pndmp import PNDMP
    from pndmp_experiments.obstacles import TARGET_MODEL_SETTINGS
    from pndmp_ros.parameters import describe

    node = {name: spec.default for name, spec in describe("demo_collector").items()}
    collector = DemoCollectorCore(
        store, model_path=tmp_path / "model.json", factory=factory,
        model_params={"n_components": node["n_components"],
                      "negative_weight": node["train_negative_weight"],
                      "random_state": node["random_seed"]},
        negative_mode=node["negative_mode"])
    fitted = PNDMP(**collector.fit_params).get_params()
    benchmarked = PNDMP(**{**TARGET_MODEL_SETTINGS,
                           **TargetLoopSettings().model_params()}).get_params()
    task = {"n_components", "negative_weight", "random_state", "n_points"}
    differ = {k: (fitted[k], benchmarked[k]) for k in fitted
              if k not in task and fitted[k] != benchmarked[k]}
    assert differ == {}, f"the node fits other settings than the benchmark: {differ}"
    collector.shutdown()
