#!/usr/bin/python3
"""Runs a scenario across values of its parameters on toehold-sim (the closed
loop in one process, the DDS stack's run tick for tick) and writes what
happened: sweep.csv (one row per run: the values, then metrics.json) and
sweep.png (success over one parameter, or a success map over two).

    deploy/sweep <scenario> KEY=v1,v2,... [KEY=...] [--jobs N] [--keep] [--out DIR]

KEY is a scenario value (key path in the YAML, e.g. walking.swing_time,
world.stairs.rise) or a controller gain as gain.NAME (toehold-sim
--list-gains). With two or more keys every combination runs. A run
succeeds when the robot did not fall and landed every planned step (the
true state, deploy/analyze's definitions). Recordings are deleted after
their analysis unless --keep.
"""
import argparse
import csv
import itertools
import json
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import analyze  # noqa: E402

BIN = os.environ.get("TOEHOLD_BIN_DIR", os.path.join(ROOT, "build", "bin"))


def parse_axis(text):
    if "=" not in text:
        raise SystemExit(f"deploy/sweep: '{text}': expected KEY=v1,v2,...")
    key, values = text.split("=", 1)
    vals = [v for v in values.split(",") if v != ""]
    if not key or not vals:
        raise SystemExit(f"deploy/sweep: '{text}': expected KEY=v1,v2,... with at least one value")
    return key, vals


def succeeded(m):
    return (not m.get("fell")) and m.get("steps_planned", 0) > 0 and m.get("steps_completed") == m.get("steps_planned")


def run_one(i, scenario, assignment, out_dir, keep):
    run = os.path.join(out_dir, f"run{i:03d}")
    os.makedirs(run, exist_ok=True)
    cmd = [os.path.join(BIN, "toehold-sim"), "--scenario", scenario, "-o", os.path.join(run, "recording.mcap"),
           "--log-level", "warn"]
    for key, value in assignment:
        if key.startswith("gain."):
            cmd += ["--gain", f"{key[5:]}={value}"]
        else:
            cmd += ["--set", f"{key}={value}"]
    t0 = time.time()
    sim = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with open(os.path.join(run, "sim.log"), "w") as f:
        f.write(" ".join(cmd) + "\n" + sim.stdout)
    if sim.returncode != 0:
        return dict(error=(sim.stdout.strip().splitlines() or ["toehold-sim failed"])[-1][:300])
    env = dict(os.environ, TOEHOLD_BAG=os.path.join(BIN, "toehold-bag"))
    a = subprocess.run([sys.executable, os.path.join(ROOT, "deploy", "analysis", "analyze.py"), run, "--scenario",
                        scenario, "--quiet", "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       env=env)
    if a.returncode != 0:
        return dict(error=(a.stdout.strip().splitlines() or ["deploy/analyze failed"])[-1][:300])
    with open(os.path.join(run, "metrics.json")) as f:
        m = json.load(f)
    if not keep:
        os.remove(os.path.join(run, "recording.mcap"))
    m["run_seconds"] = round(time.time() - t0, 2)
    return m


def plot(axes, rows, scenario, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7.5, 5))
    if len(axes) == 1:
        key, vals = axes[0]
        x = np.arange(len(vals))
        ok = [1.0 if r["success"] else 0.0 for r in rows]
        steps = [(r.get("steps_completed") or 0) / max(1, r.get("steps_planned") or 1) for r in rows]
        ax.bar(x, steps, color=["tab:green" if o else "tab:red" for o in ok], label="landed steps / planned")
        for xi, h, r in zip(x, steps, rows):
            text = "ok" if r["success"] else ("error" if r.get("error") else "fell: " + analyze.fall_step_text(r)
                                              if r.get("fell") else f"{r.get('steps_completed')} steps")
            ax.text(xi, min(h, 0.8) + 0.02, text, ha="center", va="bottom", rotation=90, fontsize=9)
        ax.set_xticks(x, vals)
        ax.set_xlabel(key)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("landed steps / planned (green: success)")
    else:
        (k1, v1), (k2, v2) = axes[0], axes[1]
        grid = np.zeros((len(v2), len(v1)))
        labels = {}
        for r in rows:
            i, j = v2.index(r[k2]), v1.index(r[k1])
            # several runs per cell when more than two keys: the fraction that succeeded
            grid[i, j] += (1.0 if r["success"] else 0.0)
            labels.setdefault((i, j), []).append(r)
        per_cell = max(1, len(rows) // (len(v1) * len(v2)))
        grid /= per_cell
        im = ax.imshow(grid, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        for (i, j), rs in labels.items():
            done = sum((r.get("steps_completed") or 0) for r in rs)
            planned = sum((r.get("steps_planned") or 0) for r in rs)
            fell = sum(1 for r in rs if r.get("fell"))
            ax.text(j, i, f"{done}/{planned}" + (" fell" if fell else ""), ha="center", va="center", fontsize=9)
        ax.set_xticks(range(len(v1)), v1)
        ax.set_yticks(range(len(v2)), v2)
        ax.set_xlabel(k1)
        ax.set_ylabel(k2)
        fig.colorbar(im, ax=ax, label="success (no fall, every step landed)")
    n_ok = sum(1 for r in rows if r["success"])
    ax.set_title(f"{scenario}: {n_ok} of {len(rows)} runs succeed (toehold-sim, true state)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv):
    p = argparse.ArgumentParser(description="Sweep a scenario's parameters on toehold-sim.")
    p.add_argument("scenario")
    p.add_argument("axes", nargs="+", metavar="KEY=v1,v2,...")
    p.add_argument("--jobs", type=int, default=2, help="runs at once (default 2: this machine's cores)")
    p.add_argument("--keep", action="store_true", help="keep every run's recording")
    p.add_argument("--out", help="output directory (default runs/<time>-sweep-<scenario>)")
    args = p.parse_args(argv)
    axes = [parse_axis(a) for a in args.axes]
    out = args.out or os.path.join(ROOT, "runs", time.strftime("%Y%m%d-%H%M%S") + "-sweep-" +
                                   os.path.basename(args.scenario).replace(".yaml", ""))
    os.makedirs(out, exist_ok=True)
    combos = list(itertools.product(*[[(k, v) for v in vals] for k, vals in axes]))
    print(f"deploy/sweep: {len(combos)} runs of '{args.scenario}' -> {out}", flush=True)
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(run_one, i, args.scenario, c, out, args.keep) for i, c in enumerate(combos)]
        rows = []
        for i, (c, fut) in enumerate(zip(combos, futures)):
            m = fut.result()
            row = {k: v for k, v in c}
            row.update(m)
            row["success"] = succeeded(m) and not m.get("error")
            rows.append(row)
            what = ("ok" if row["success"] else f"error: {m['error']}" if m.get("error") else
                    "fell: " + analyze.fall_step_text(m) if m.get("fell") else f"{m.get('steps_completed')} steps")
            print(f"  [{i + 1}/{len(combos)}] {' '.join(f'{k}={v}' for k, v in c)}: {what}", flush=True)
    keys = [k for k, _ in axes]
    columns = keys + ["success", "error"] + analyze.KEYS + ["run_seconds"]
    with open(os.path.join(out, "sweep.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (json.dumps(r[k]) if isinstance(r.get(k), list) else r.get(k)) for k in columns})
    plot(axes, rows, args.scenario, os.path.join(out, "sweep.png"))
    print(f"deploy/sweep: {sum(r['success'] for r in rows)} of {len(rows)} succeed; wrote {out}/sweep.csv and sweep.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
