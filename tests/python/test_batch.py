"""partgrasp.batch() and the Dask example (bindings/python/examples/dask_batch.py).

The Dask tests run a LocalCluster of two worker processes on this machine and check that it
gives the single-process results field by field (every field but the stage times, which differ
between any two runs), and that a worker killed in the middle of its shard has the shard run
again without a lost or duplicated result. They skip, saying so, without Debian's
python3-distributed.
"""

import json
import os
import pathlib
import sys

import pytest

import partgrasp

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "bindings" / "python" / "examples"

INPUTS = ["builtin:mug", "builtin:torus", "builtin:box", "builtin:sphere",
          "synth:cup:3", "synth:hammer:4", "synth:cup:5"]


@pytest.fixture(scope="module")
def dataset_file(builtin_dataset, tmp_path_factory):
    path = tmp_path_factory.mktemp("batch") / "builtin.pgds"
    builtin_dataset.save(str(path))
    return str(path)


def read_results(out):
    """{result file name: its JSON without the stage times}."""
    results = {}
    for f in sorted((pathlib.Path(out) / "results").glob("*.json")):
        if f.name.endswith(".error.json"):
            continue
        j = json.loads(f.read_text())
        j.pop("times_s")
        results[f.name] = j
    return results


def without_run_fields(item):
    """A summary line without what differs between runs: seconds and whether it resumed."""
    return {k: v for k, v in item.items() if k not in ("seconds", "resumed")}


def test_batch_writes_one_result_per_input_and_records_failures(dataset_file, tmp_path):
    bad = tmp_path / "truncated.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n")
    summary = partgrasp.batch("segment", INPUTS[:3] + [str(bad)], str(tmp_path / "out"),
                              dataset=dataset_file, threads=2)
    assert summary["ok"] == 3 and summary["failed"] == 1
    assert [item["input"] for item in summary["items"]] == INPUTS[:3] + [str(bad)]
    failed = summary["items"][3]
    assert failed["status"] == "failed" and failed["result"] is None
    assert failed["error"]["type"] == "ParseError"
    assert "truncated.off line 2: the counts" in failed["error"]["message"]
    lines = (tmp_path / "out" / "summary.jsonl").read_text().splitlines()
    assert [json.loads(line) for line in lines] == summary["items"]
    results = read_results(tmp_path / "out")
    assert len(results) == 3
    mug = results[summary["items"][0]["result"].split("/")[-1]]
    assert mug["category"] == "mug" and len(mug["point_labels"]) == mug["points"]
    # A second run with resume finds the three results and retries the failed input.
    again = partgrasp.batch("segment", INPUTS[:3] + [str(bad)], str(tmp_path / "out"),
                            dataset=dataset_file, resume=True)
    assert [item["resumed"] for item in again["items"]] == [True, True, True, False]
    assert again["items"][3]["error"] == failed["error"]


def test_batch_errors_before_running(dataset_file, tmp_path):
    with pytest.raises(partgrasp.InvalidInput, match="listed twice"):
        partgrasp.batch("categorize", ["builtin:mug", "builtin:mug"], str(tmp_path),
                        dataset=dataset_file)
    with pytest.raises(partgrasp.InvalidInput, match="expected I/N"):
        partgrasp.batch("categorize", ["builtin:mug"], str(tmp_path), dataset=dataset_file,
                        shard=3, shards=2)
    with pytest.raises(partgrasp.ParseError, match="cannot open"):
        partgrasp.batch("categorize", ["builtin:mug"], str(tmp_path),
                        dataset=str(tmp_path / "none.pgds"))
    with pytest.raises(partgrasp.InvalidInput, match="expected categorize, segment or plan"):
        partgrasp.batch("label", ["builtin:mug"], str(tmp_path), dataset=dataset_file)


# --- Dask ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def dask_batch():
    pytest.importorskip("distributed", reason="Debian's python3-distributed is not installed")
    sys.path.insert(0, str(EXAMPLES))
    try:
        import dask_batch as module
    finally:
        sys.path.remove(str(EXAMPLES))
    return module


def local_client(env=None):
    from distributed import Client, LocalCluster

    # Worker processes inherit the environment (the test hook) at start.
    saved = dict(os.environ)
    os.environ.update(env or {})
    try:
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
    finally:
        os.environ.clear()
        os.environ.update(saved)
    return Client(cluster), cluster


def test_local_cluster_gives_the_single_process_results(dask_batch, dataset_file, tmp_path):
    single = partgrasp.batch("segment", INPUTS, str(tmp_path / "single"), dataset=dataset_file,
                             threads=1)
    client, cluster = local_client()
    with cluster, client:
        merged = dask_batch.dask_batch(client, "segment", INPUTS, str(tmp_path / "dask"),
                                       dataset=dataset_file, shards=3, threads=1)
    assert merged["shards"] == 3 and merged["failed"] == 0
    assert [without_run_fields(i) for i in merged["items"]] == \
        [without_run_fields(i) for i in single["items"]]
    expected = read_results(tmp_path / "single")
    got = read_results(tmp_path / "dask")
    assert sorted(got) == sorted(expected)
    for name, result in expected.items():
        assert got[name] == result, name
    merged_lines = (tmp_path / "dask" / "summary.jsonl").read_text().splitlines()
    assert [json.loads(line)["input"] for line in merged_lines] == INPUTS


def test_a_killed_worker_has_its_shard_retried_without_loss_or_duplicates(
        dask_batch, dataset_file, tmp_path):
    marker = tmp_path / "aborted-once"
    # The first worker process to finish a result aborts (as if killed); the marker keeps the
    # retried shard, and the restarted worker, from aborting again.
    client, cluster = local_client({"PARTGRASP_TEST_ABORT_AFTER_RESULTS": "1",
                                    "PARTGRASP_TEST_ABORT_ONCE": str(marker)})
    with cluster, client:
        merged = dask_batch.dask_batch(client, "categorize", INPUTS, str(tmp_path / "out"),
                                       dataset=dataset_file, shards=2, threads=1)
    assert marker.exists(), "the test hook never aborted a worker"
    assert merged["failed"] == 0
    assert [item["input"] for item in merged["items"]] == INPUTS  # each exactly once
    # The aborted shard's first result survived the abort and was not run again.
    assert merged["resumed"] >= 1
    results = read_results(tmp_path / "out")
    assert sorted(results) == sorted(item["result"].split("/")[-1] for item in merged["items"])
    single = partgrasp.batch("categorize", INPUTS, str(tmp_path / "single"),
                             dataset=dataset_file)
    assert read_results(tmp_path / "single") == results
