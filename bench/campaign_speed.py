"""Campaign throughput: unit-battery runs per minute on the process pool and on Dask.

The same small campaign (default 4 units × 1 temperature, tuned controller, 2 workers)
runs on the local spawn process pool and on a Dask ``LocalCluster`` with 2 worker
processes of one thread each, in the same run; prints pairs/minute for each, their ratio
and whether both gave the same records. Start-up (spawning the pool, the cluster, the
workers' imports and JIT compilation) is counted in both, as a user would see it.
Run: .venv/bin/python bench/campaign_speed.py [UNITS] [WORKERS]
"""

from __future__ import annotations

import sys
import time

from app.campaign import CampaignSpec, run_campaign


def main() -> None:
    units = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    workers = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    spec = CampaignSpec(units=units, temperatures_c=(20.0,), seed=0, controller="tuned")
    pairs = units

    t0 = time.perf_counter()
    pool = run_campaign(spec, workers=workers)
    pool_s = time.perf_counter() - t0

    from distributed import LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        dask = run_campaign(spec, scheduler=cluster.scheduler_address)
    dask_s = time.perf_counter() - t0

    same = [{k: v for k, v in r.items() if k != "run_s"} for r in pool.records] == [
        {k: v for k, v in r.items() if k != "run_s"} for r in dask.records
    ]
    per_pair = sum(r["run_s"] for r in pool.records) / pairs
    print(f"campaign: {units} units × 1 temperature, tuned controller, {workers} workers")
    print(f"one pair in a worker (battery of 16 steps, 16 s simulated): {per_pair:.1f} s")
    print(f"process pool : {pool_s:6.1f} s  {60 * pairs / pool_s:6.2f} unit-battery runs/min")
    print(f"Dask cluster : {dask_s:6.1f} s  {60 * pairs / dask_s:6.2f} unit-battery runs/min")
    print(f"ratio Dask/pool throughput: {pool_s / dask_s:.2f}; same records: {same}")


if __name__ == "__main__":
    main()
