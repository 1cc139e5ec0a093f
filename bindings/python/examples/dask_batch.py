#!/usr/bin/env python3
"""Runs a partgrasp batch (categorize, segment or plan) over many machines with Dask.

The inputs are cut into shards; each Dask task runs one shard with partgrasp.batch(), which
writes its results into the shared output folder and its summary-<I>-of-<N>.jsonl. When a
worker dies mid-shard, Dask runs the shard again elsewhere; the shard resumes (results already
written are kept, not recomputed), so no result is lost or written twice. At the end the shard
summaries are merged into OUT/summary.jsonl, in input order. partgrasp schedules nothing itself.

Here, on this machine (a LocalCluster of worker processes):

    PYTHONPATH=build/bindings/python python3 bindings/python/examples/dask_batch.py segment \\
        --dataset ds.pgds --inputs 'clouds/*.pcd' --out results --local-workers 2

On a cluster: start `dask scheduler` on one machine and `dask worker tcp://HOST:8786` on the
others (each with partgrasp importable), put the dataset and the inputs where every worker sees
them under the same path (a shared filesystem), and pass --scheduler tcp://HOST:8786.
"""

import argparse
import json
import os
import sys

import partgrasp

if __name__ != "__main__":
    # Imported (say by a test or your own driver), this module need not be importable on the
    # workers: its functions travel by value. Run as a script, __main__'s always do.
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])


def run_shard(task, inputs, out, dataset, shard, shards, threads, options):
    """One Dask task: shard `shard` of `shards`, resumed, so a retry skips finished inputs."""
    import partgrasp as pg  # imported on the worker

    return pg.batch(task, inputs, out, dataset=dataset, shard=shard, shards=shards,
                    resume=True, threads=threads, **options)


def write_atomically(path, text):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def dask_batch(client, task, inputs, out, dataset=None, shards=None, threads=1, **options):
    """Maps the shards of a batch over `client` (a distributed.Client) and merges their
    summaries into out/summary.jsonl. Returns the merged summary: 'items' in input order and
    the 'ok', 'failed', 'resumed' counts.

    inputs: as for partgrasp.batch (files, globs, list files), expanded here once so that every
    shard sees the same list. shards: default twice the workers' threads. threads: partgrasp
    threads per task (match the workers' --nthreads).
    """
    expanded = partgrasp.expand_inputs(inputs)
    if shards is None:
        shards = max(1, 2 * sum(client.nthreads().values()))
    shards = min(shards, len(expanded))
    os.makedirs(out, exist_ok=True)
    futures = [
        client.submit(run_shard, task, expanded, out, dataset, i, shards, threads, options,
                      key=f"partgrasp-batch-{task}-{i}-of-{shards}", pure=False)
        for i in range(shards)
    ]
    summaries = client.gather(futures)
    # Input i ran in shard i % shards, as its (i // shards)-th item.
    items = [summaries[i % shards]["items"][i // shards] for i in range(len(expanded))]
    write_atomically(os.path.join(out, "summary.jsonl"),
                     "".join(json.dumps(item, sort_keys=True) + "\n" for item in items))
    return {
        "items": items,
        "ok": sum(item["status"] == "ok" for item in items),
        "failed": sum(item["status"] == "failed" for item in items),
        "resumed": sum(item["resumed"] for item in items),
        "shards": shards,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("task", choices=["categorize", "segment", "plan"])
    parser.add_argument("--dataset", help="the part dataset file (every worker must see it)")
    parser.add_argument("--inputs", nargs="+", required=True)
    parser.add_argument("--out", required=True, help="output folder (shared by the workers)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running scheduler, tcp://HOST:8786")
    where.add_argument("--local-workers", type=int, default=2,
                       help="start a LocalCluster of this many worker processes (default 2)")
    parser.add_argument("--shards", type=int, help="default: twice the workers' threads")
    parser.add_argument("--threads", type=int, default=1, help="partgrasp threads per task")
    parser.add_argument("--task", dest="plan_task", help="plan: CATEGORY:PART")
    parser.add_argument("--category", help="segment: the known category")
    args = parser.parse_args(argv)

    from distributed import Client, LocalCluster

    options = {}
    if args.plan_task:
        options["plan_task"] = args.plan_task
    if args.category:
        options["category"] = args.category
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.local_workers, threads_per_worker=args.threads,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    with client:
        merged = dask_batch(client, args.task, args.inputs, args.out, dataset=args.dataset,
                            shards=args.shards, threads=args.threads, **options)
    print(f"{len(merged['items'])} inputs in {merged['shards']} shards: {merged['ok']} ok "
          f"({merged['resumed']} resumed), {merged['failed']} failed; "
          f"wrote {os.path.join(args.out, 'summary.jsonl')}")
    return 1 if merged["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
