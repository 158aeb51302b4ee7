#!/usr/bin/python3
"""Metrics and plots of a run, from its recording alone.

    deploy/analyze <run dir | recording.mcap> [--out DIR] [--no-plots] [--quiet]

Reads the recording with `toehold-bag export` (the schemas stored in the
file decode it), computes the metrics CONTROL-NOTES.md defines (true state
from ground_truth against planner_reference) and writes metrics.json,
plots/fig6_tracking.png and plots/fig7_overhead.png next to the recording
(or into --out), then prints a short table. Exit status 0, or 2 on a
missing or unreadable recording.

Wall-clock fields (wall_seconds, realtime_factor, controller_tick_us_*) vary
from run to run, and samples_not_recorded (what the recorder says it lost:
it never holds the stack back, so a recorder that falls behind loses
samples) is the recording's, not the run's; every other value depends on the
simulated run only.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOPICS = ["ground_truth", "planner_reference", "controller_diagnostics", "joint_command"]
STATES = {"WALKING_HALT": 0, "WALKING_TRANSFER": 1, "WALKING_SINGLE_SUPPORT": 2, "WALKING_FALLEN": 3}
CONSTRAINTS = {"FOOT_FREE": 0, "FOOT_FLAT": 1, "FOOT_TOE_LINE": 2}
WALL_CLOCK_KEYS = ("wall_seconds", "realtime_factor", "controller_tick_us_p50", "controller_tick_us_p99")
RECORDING_KEYS = ("samples_not_recorded",)  # the recording's losses, not the run's
KEYS = ["scenario", "fell", "fall_time_s", "fall_step", "fall_state", "steps_planned", "steps_completed",
        "seconds_per_10_steps", "com_height_error_max_m",
        "com_height_error_rms_m", "touchdown_error_mm_mean", "touchdown_error_mm_max",
        "touchdown_error_mm_by_step",
        "icp_error_at_single_support_mm_mean", "icp_error_at_single_support_mm_max",
        "icp_error_at_single_support_mm_by_step", "toe_only_stance_fraction", "non_foot_contacts",
        "non_foot_penetration_max_mm", "non_foot_penetration_seconds", "non_foot_penetration_links",
        "joint_limit_impacts", "joint_limit_impact_speed_max", "joint_limit_impact_joints",
        "sim_seconds", "wall_seconds", "realtime_factor", "controller_tick_us_p50",
        "controller_tick_us_p99", "ticks", "missed_ticks", "samples_not_recorded", "runs_in_recording"]
FELL_HEIGHT_ERROR = 0.25  # m: the true CoM this far from z_d counts as a fall
FELL_TILT = 1.0           # rad: the true pelvis this far from upright counts as a fall
LANDED_TOLERANCE = 0.03   # m: a step counts when the true sole lands this close to its target
LANDED_CONTACT_WINDOW = 0.05  # s: ... and the foot touches the world within this time of the touchdown
MAX_CMP_OFFSET = 0.05     # m: the controller's default limit on the CMP offset (controller::Gains)
STATE_NAMES = ["halt", "transfer", "single support", "fallen"]
LIMIT_ZONE = 2e-3          # rad: a joint this close to a URDF limit is at its stop
LIMIT_IMPACT_SPEED = 1.0   # rad/s: ... and arriving faster than this counts as an impact


class AnalysisError(Exception):
    pass


def bag_binary():
    return os.environ.get("TOEHOLD_BAG", os.path.join(ROOT, "build", "bin", "toehold-bag"))


def load_topic(recording, topic, tmp):
    """One topic as {column: numpy array}; enum columns map through STATES/CONSTRAINTS."""
    path = os.path.join(tmp, topic + ".csv")
    r = subprocess.run([bag_binary(), "export", recording, "--topic", "toehold/" + topic, "-o", path],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise AnalysisError(f"toehold-bag export {topic}: {r.stderr.strip() or r.stdout.strip()}")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        rows = list(reader)
    if header is None or not rows:
        raise AnalysisError(f"{recording}: expected samples on toehold/{topic}, got none")
    cols = {}
    for i, name in enumerate(header):
        raw = [row[i] for row in rows]
        try:
            cols[name] = np.array([float(v) for v in raw])
        except ValueError:
            table = {**STATES, **CONSTRAINTS, "true": 1, "false": 0}
            if all(v in table for v in raw):
                cols[name] = np.array([table[v] for v in raw], dtype=float)
            else:
                cols[name] = np.array(raw, dtype=object)
    return cols


def recorder_dropped(recording):
    """{topic: samples} toehold-recorder says it lost (its toehold.recorder metadata, via toehold-bag info):
    {} when it lost none or the recording has no such record (toehold-sim's loses nothing)."""
    r = subprocess.run([bag_binary(), "info", recording], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise AnalysisError(f"toehold-bag info: {r.stderr.strip() or r.stdout.strip()}")
    out = {}
    for line in r.stdout.splitlines():
        if line.startswith("Dropped:"):
            for item in line.split(":", 1)[1].split(","):
                topic, n = item.split()
                out[topic] = int(n)
    return out


# A plant started again (deploy/launch `restart`) runs its scenario again
# from tick 0 into the same recording: a run starts wherever ground truth's
# tick falls back by more than this from one sample to the next, in
# recording order. Only the last run is analysed (the one that went on to
# the end); by tick alone, the first run's early ticks would stand in for
# the second's.
RUN_RESTART_TICKS = 100


def run_starts(cols):
    """The log times (ns) at which each run in a topic's samples starts, in recording order."""
    order = np.argsort(cols["log_time_ns"], kind="stable")
    ticks = cols["header.tick"].astype(np.int64)[order]
    log_time = cols["log_time_ns"][order]
    new = np.nonzero(ticks[1:] < ticks[:-1] - RUN_RESTART_TICKS)[0] + 1
    return [log_time[0]] + [log_time[i] for i in new]


def since(cols, log_time_ns):
    """The samples recorded at or after log_time_ns."""
    keep = cols["log_time_ns"] >= log_time_ns
    return {k: v[keep] for k, v in cols.items()}


def by_tick(cols):
    """Keeps the first sample of each tick (lockstep re-sends repeat a tick), sorted by tick."""
    ticks = cols["header.tick"].astype(np.int64)
    _, first = np.unique(ticks, return_index=True)
    return {k: v[first] for k, v in cols.items()}


def vec(cols, prefix):
    return np.stack([cols[prefix + ".x"], cols[prefix + ".y"], cols[prefix + ".z"]], axis=1)


def align(ref_ticks, cols):
    """Rows of `cols` at the ticks `ref_ticks` (which must all be present)."""
    idx = np.searchsorted(cols["header.tick"], ref_ticks)
    idx = np.clip(idx, 0, len(cols["header.tick"]) - 1)
    ok = cols["header.tick"][idx] == ref_ticks
    return idx, ok


def mean_or_none(a):
    return float(np.mean(a)) if len(a) else None


def max_or_none(a):
    return float(np.max(a)) if len(a) else None


def rounded(v, digits=6):
    if v is None:
        return None
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, np.integer)):
        return int(v)
    v = float(v)
    if not math.isfinite(v):
        return None
    return float(f"{v:.{digits}g}")


def moving_joints(urdf=None):
    """The URDF's root element and its moving joints, in file order (the model's joint order)."""
    import xml.etree.ElementTree as ET
    root = ET.parse(urdf or os.path.join(ROOT, "model", "urdf", "toehold.urdf")).getroot()
    return root, [j for j in root.findall("joint") if j.get("type") != "fixed"]


def body_names(urdf=None):
    """Model body names by index (body 0 = the root link, body b = the child of moving joint b - 1, in file order)."""
    root, joints = moving_joints(urdf)
    children = {j.find("child").get("link") for j in root.findall("joint")}
    base = [l.get("name") for l in root.findall("link") if l.get("name") not in children]
    return base + [j.find("child").get("link") for j in joints]


def joint_limits(urdf=None):
    """(name, lower, upper) of each moving joint, in the model's (file) order."""
    return [(j.get("name"), float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
            for j in moving_joints(urdf)[1]]


def limit_impacts(rs, t_end):
    """Joints arriving at a URDF limit (within LIMIT_ZONE) faster than LIMIT_IMPACT_SPEED before t_end,
    from robot_state's encoders: [(time, joint, speed)]."""
    t = rs["header.stamp_ns"] * 1e-9
    out = []
    for j, (name, lo, hi) in enumerate(joint_limits()):
        if f"q[{j}]" not in rs:
            break
        q, qd = rs[f"q[{j}]"], rs[f"qd[{j}]"]
        at = (q <= lo + LIMIT_ZONE) | (q >= hi - LIMIT_ZONE)
        for i in np.nonzero(at[1:] & ~at[:-1])[0] + 1:
            if t[i] < t_end and abs(qd[i - 1]) > LIMIT_IMPACT_SPEED:
                out.append((float(t[i]), name, abs(float(qd[i - 1]))))
    return sorted(out)


def tilt_of(w, x, y, z):
    """Angle between the body's z axis and the world's, from a unit quaternion."""
    return np.arccos(np.clip(1 - 2 * (x * x + y * y), -1, 1))


def analyze(recording, scenario):
    with tempfile.TemporaryDirectory(prefix="toehold-analyze-") as tmp:
        raw = {t: load_topic(recording, t, tmp) for t in TOPICS}
        starts = run_starts(raw["ground_truth"])
        data = {t: by_tick(since(raw[t], starts[-1])) for t in TOPICS}
        for t in TOPICS:
            if len(data[t]["header.tick"]) == 0:
                raise AnalysisError(f"{recording}: expected samples on toehold/{t} in its last run "
                                    f"(of {len(starts)}), got none")
        dropped = recorder_dropped(recording)
        try:  # the encoders (joint-limit impacts); a recording without them has none to count
            robot_state = by_tick(since(load_topic(recording, "robot_state", tmp), starts[-1]))
        except AnalysisError:
            robot_state = None
    gt, ref, diag, cmd = (data[t] for t in TOPICS)
    # Everything on the planner's ticks that ground truth and the controller's
    # diagnostics also have (ground truth of the same tick is the state the
    # reference was computed for). A service's first sample can precede the
    # recorder's discovery of it; such startup ticks are left out.
    common = np.intersect1d(np.intersect1d(ref["header.tick"], gt["header.tick"]), diag["header.tick"])
    if len(common) == 0:
        raise AnalysisError("no tick has ground_truth, planner_reference and controller_diagnostics together")
    ref = {k: v[np.isin(ref["header.tick"], common)] for k, v in ref.items()}
    ticks = ref["header.tick"]
    gi, _ = align(ticks, gt)
    di, _ = align(ticks, diag)
    t = ref["header.stamp_ns"] * 1e-9
    state = ref["state"].astype(int)
    com = vec(gt, "com")[gi]
    com_v = vec(gt, "com_velocity")[gi]
    z_d = ref["com_height"]
    completed = ref["steps_completed"].astype(int)
    planned = int(ref["steps_planned"][-1])
    walking = np.nonzero(state != 0)[0]
    start = int(walking[0]) if len(walking) else None
    # A fall, from the true state: the CoM far from its reference or the pelvis far from upright.
    tilt = tilt_of(*(gt[f"pelvis.orientation.{c}"][gi] for c in "wxyz"))
    fallen = (np.abs(com[:, 2] - z_d) > FELL_HEIGHT_ERROR) | (tilt > FELL_TILT)
    fall_k = int(np.argmax(fallen)) if fallen.any() else None
    fell = fall_k is not None
    horizon = fall_k if fell else len(t)  # ticks before the fall

    # Touchdown: the landing foot's true sole vs its final desired position
    # (the planner keeps the footstep target as the landed foot's reference).
    # A step counts only when that foot really landed there before any fall.
    constraint = np.stack([ref["feet[0].constraint"], ref["feet[1].constraint"]], axis=1).astype(int)
    soles = np.stack([vec(gt, "feet[0].position")[gi], vec(gt, "feet[1].position")[gi]], axis=1)
    sole_ref = np.stack([vec(ref, "feet[0].pose.position"), vec(ref, "feet[1].pose.position")], axis=1)
    in_contact = np.stack([gt[f"contacts[{c}].in_contact"][gi] for c in range(8)], axis=1).astype(bool)
    touchdowns = [int(k) for k in np.nonzero(np.diff(completed) > 0)[0] + 1 if k < horizon]
    td_err, td_feet, landed_ticks = [], [], []
    for k in touchdowns:
        for f in (f for f in (0, 1) if constraint[k - 1, f] == 0 and constraint[k, f] != 0):
            err = np.linalg.norm(soles[k, f] - sole_ref[k, f])
            td_err.append(1e3 * err)
            td_feet.append((k, f))
            near = (t >= t[k]) & (t <= t[k] + LANDED_CONTACT_WINDOW)
            if err <= LANDED_TOLERANCE and in_contact[near][:, 4 * f:4 * f + 4].any():
                landed_ticks.append(k)
    td_err = np.array(td_err)
    end = landed_ticks[-1] if landed_ticks else (horizon - 1)

    # CoM height error, start command to the last landed step (or the fall).
    window = slice(start, end + 1) if start is not None else slice(0, 0)
    height_err = np.abs(com[window, 2] - z_d[window])

    # ICP at the transfer -> single support switch, from the true CoM and the controller's omega0.
    omega0 = diag["omega0"][di]
    icp = com[:, :2] + com_v[:, :2] / np.where(omega0 > 0, omega0, np.nan)[:, None]
    icp_d = np.stack([ref["icp.x"], ref["icp.y"]], axis=1)
    icp_err = 1e3 * np.linalg.norm(icp - icp_d, axis=1)
    switches = np.nonzero((state[1:] == 2) & (state[:-1] == 1))[0] + 1
    switches = switches[switches < horizon]
    icp_ss = icp_err[switches]
    icp_ss = icp_ss[np.isfinite(icp_ss)]  # a switch while the controller is in safe damping has no omega0

    # Toes-only stance: toe-line stance feet with both heel points off the ground.
    toe_samples = toe_only = 0
    for f in (0, 1):
        sel = np.zeros(len(t), bool)
        sel[window] = True
        sel &= constraint[:, f] == 2
        heels = in_contact[:, 4 * f + 2] | in_contact[:, 4 * f + 3]
        toe_samples += int(sel.sum())
        toe_only += int((sel & ~heels).sum())
    toe_fraction = toe_only / toe_samples if toe_samples else None

    # Non-foot links in the world (contact episodes; under the paper's ground
    # model, contact.non_foot: detect, they pass through it: depth, time, names).
    nf = gt["non_foot_contact_count"] > 0
    non_foot = int(np.sum(nf[1:] & ~nf[:-1]) + (1 if len(nf) and nf[0] else 0))
    depth = gt["non_foot_penetration"] if "non_foot_penetration" in gt else np.zeros(len(nf))
    dt = float(np.median(np.diff(gt["header.stamp_ns"]))) * 1e-9 if len(nf) > 1 else 0.0
    mask = 0
    for v in gt["non_foot_contact_links"][nf]:
        mask |= int(v)
    names = body_names()
    nf_links = sorted(names[b] if b < len(names) else f"body {b}" for b in range(64) if mask >> b & 1)

    # Joints arriving at their URDF limits at speed, before any fall (the plant's stops take the blow).
    impacts = limit_impacts(robot_state, t[fall_k] if fell else math.inf) if robot_state is not None else None

    # Pace: from the start command to the tenth landed step; none unless ten landed.
    t_start = t[start] if start is not None else None
    per10 = (t[landed_ticks[9]] - t_start) if len(landed_ticks) >= 10 and t_start is not None else None
    sim_seconds = gt["header.stamp_ns"][-1] * 1e-9
    wall = (gt["log_time_ns"][-1] - gt["log_time_ns"][0]) * 1e-9
    tick_us = diag["compute_time_us"]
    # Ticks the plant stepped without the controller's command for them, from
    # the first recorded command on (the last published state is never stepped from).
    # The recording may lack a command the plant did step with: the recorder
    # says how many joint_command samples it lost, and each explains at most
    # one tick, so missed_ticks is then a lower bound (exact when it lost none).
    stepped = gt["header.tick"][:-1]
    stepped = stepped[stepped >= cmd["header.tick"][0]]
    unrecorded = int(np.sum(~np.isin(stepped, cmd["header.tick"])))
    missed = max(0, unrecorded - dropped.get("toehold/joint_command", 0))

    metrics = {
        "scenario": scenario,
        "fell": fell,
        "fall_time_s": rounded(t[fall_k]) if fell else None,
        # The step being taken when the robot fell; steps_planned + 1 when it
        # fell after its last step (in the final halt).
        "fall_step": len(landed_ticks) + 1 if fell else None,
        "fall_state": STATE_NAMES[state[fall_k]] if fell else None,
        "steps_planned": planned,
        "steps_completed": len(landed_ticks),
        "seconds_per_10_steps": rounded(per10),
        "com_height_error_max_m": rounded(max_or_none(height_err)),
        "com_height_error_rms_m": rounded(math.sqrt(np.mean(height_err ** 2)) if len(height_err) else None),
        "touchdown_error_mm_mean": rounded(mean_or_none(td_err)),
        "touchdown_error_mm_max": rounded(max_or_none(td_err)),
        # Every touchdown before the fall, in order (a footstep landing off its target shows here).
        "touchdown_error_mm_by_step": [rounded(float(e)) for e in td_err],
        "icp_error_at_single_support_mm_mean": rounded(mean_or_none(icp_ss)),
        "icp_error_at_single_support_mm_max": rounded(max_or_none(icp_ss)),
        # Every switch to single support, in order (one bad switch in the mean shows here).
        "icp_error_at_single_support_mm_by_step": [rounded(float(e)) for e in icp_ss],
        "toe_only_stance_fraction": rounded(toe_fraction),
        "non_foot_contacts": non_foot,
        "non_foot_penetration_max_mm": rounded(1e3 * float(np.max(depth)) if len(depth) else 0.0),
        "non_foot_penetration_seconds": rounded(float(np.sum(nf)) * dt),
        "non_foot_penetration_links": nf_links,
        "joint_limit_impacts": len(impacts) if impacts is not None else None,
        "joint_limit_impact_speed_max":
            rounded(max((i[2] for i in impacts), default=0.0)) if impacts is not None else None,
        "joint_limit_impact_joints": sorted({i[1] for i in impacts}) if impacts is not None else None,
        "sim_seconds": rounded(sim_seconds),
        "wall_seconds": rounded(wall, 4),
        "realtime_factor": rounded(sim_seconds / wall if wall > 0 else None, 4),
        "controller_tick_us_p50": rounded(float(np.percentile(tick_us, 50)), 4),
        "controller_tick_us_p99": rounded(float(np.percentile(tick_us, 99)), 4),
        "ticks": int(gt["header.tick"][-1]) + 1,  # states 0..last (a sample the recorder missed still counts)
        "missed_ticks": missed,
        "samples_not_recorded": sum(dropped.values()),
        "runs_in_recording": len(starts),  # > 1: the plant was started again; the last run is analysed
    }
    assert list(metrics) == KEYS
    series = dict(t=t, state=state, com=com, z_d=z_d, constraint=constraint, soles=soles, sole_ref=sole_ref,
                  icp=icp, icp_d=icp_d, icp_err=icp_err, start=start, end=end, td_feet=td_feet,
                  contacts=np.stack([vec(gt, f"contacts[{c}].position")[gi] for c in range(8)], axis=1),
                  switches=switches, landed=landed_ticks, fall_k=fall_k, in_contact=in_contact,
                  cmp_offset=np.stack([diag["cmp_offset.x"][di], diag["cmp_offset.y"][di]], axis=1),
                  height_err=com[:, 2] - z_d)
    return metrics, series


def fall_step_text(m):
    if m["fall_step"] > m["steps_planned"]:
        return f"after the last of {m['steps_planned']} steps"
    return f"step {m['fall_step']}"


def plot(series, metrics, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(out_dir, exist_ok=True)
    t = series["t"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].step(t, series["state"], where="post", color="k")
    ax[0].set_yticks([0, 1, 2], ["halt", "transfer", "single\nsupport"])
    ax[0].set_ylabel("state")
    ax[1].plot(t, series["z_d"], label="desired $z_d = f(x)$")
    ax[1].plot(t, series["com"][:, 2], "--", label="actual (true)")
    ax[1].set_ylabel("CoM height [m]")
    ax[1].legend(loc="upper left")
    swing_err = np.full(len(t), np.nan)
    for f in (0, 1):
        free = series["constraint"][:, f] == 0
        e = 1e3 * np.linalg.norm(series["soles"][:, f] - series["sole_ref"][:, f], axis=1)
        swing_err[free] = e[free]
    ax[2].plot(t, swing_err, color="tab:green")
    ax[2].set_ylabel("swing foot\nposition error [mm]")
    ax[3].plot(t, series["icp_err"], color="tab:red")
    ax[3].set_ylabel("ICP error [mm]")
    ax[3].set_xlabel("time [s]")
    top = np.nanpercentile(series["icp_err"], 99) if np.isfinite(series["icp_err"]).any() else 1
    ax[3].set_ylim(0, max(5, 1.2 * top))
    if series["start"] is not None:
        for a in ax:
            a.axvline(t[series["start"]], color="0.6", lw=0.8, ls=":")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"{metrics['scenario']}: states and tracking (cf. the paper's Fig. 6)")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "fig6_tracking.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 6))
    contacts = series["contacts"]
    for k, f in series["td_feet"]:
        pts = contacts[k, 4 * f:4 * f + 4, :2][[0, 1, 3, 2, 0]]  # toe l, toe r, heel r, heel l
        ax.plot(pts[:, 0], pts[:, 1], color="tab:blue" if f == 0 else "tab:orange", lw=1)
    for f in (0, 1):
        pts = contacts[0, 4 * f:4 * f + 4, :2][[0, 1, 3, 2, 0]]
        ax.plot(pts[:, 0], pts[:, 1], color="0.5", lw=1)
    ax.plot(series["com"][:, 0], series["com"][:, 1], color="k", label="CoM")
    ax.plot(series["icp"][:, 0], series["icp"][:, 1], color="tab:red", lw=0.8, label="ICP (true)")
    ax.plot(series["icp_d"][:, 0], series["icp_d"][:, 1], "--", color="tab:purple", lw=0.8, label="ICP desired")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(f"{metrics['scenario']}: CoM and ICP paths with the footholds (cf. Fig. 7)")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "fig7_overhead.png"), dpi=110)
    plt.close(fig)


def plot_steps(series, metrics, out_dir):
    """plots/steps.png: what each step did, so the cause of a fall is one picture away: sagittal
    and lateral ICP against the reference, the CMP offset against its limit, the height error,
    and the contact state of each foot's four points, with the landed steps and the fall marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, start = series["t"], series["start"]
    if start is None:
        return
    last = series["fall_k"] + 500 if series["fall_k"] is not None else len(t)
    sel = slice(max(start - 200, 0), min(last, len(t)))
    ts = t[sel]
    fig, ax = plt.subplots(6, 1, figsize=(12, 13), sharex=True,
                           gridspec_kw=dict(height_ratios=[1, 2, 2, 2, 2, 2]))
    ax[0].step(ts, series["state"][sel], where="post", color="k")
    ax[0].set_yticks([0, 1, 2], ["halt", "transfer", "single"])
    for i, (name, c) in enumerate((("sagittal (x)", 0), ("lateral (y)", 1))):
        a = ax[1 + i]
        a.plot(ts, series["icp"][sel, c], color="tab:red", lw=1, label="ICP (true)")
        a.plot(ts, series["icp_d"][sel, c], "--", color="tab:purple", lw=1, label="ICP desired")
        a.plot(ts, series["com"][sel, c], color="k", lw=0.8, label="CoM (true)")
        a.set_ylabel(f"{name} [m]")
        a.legend(loc="upper left", fontsize=8)
    off = 1e3 * series["cmp_offset"][sel]
    ax[3].plot(ts, off[:, 0], label="x")
    ax[3].plot(ts, off[:, 1], label="y")
    for lim in (-1e3 * MAX_CMP_OFFSET, 1e3 * MAX_CMP_OFFSET):
        ax[3].axhline(lim, color="0.4", ls=":", lw=1)
    ax[3].set_ylabel("CMP offset [mm]\n(limit dotted)")
    ax[3].legend(loc="upper left", fontsize=8)
    ax[4].plot(ts, 1e3 * series["height_err"][sel], color="tab:blue")
    ax[4].set_ylabel("CoM height error\n(true - z_d) [mm]")
    lim = 1e3 * FELL_HEIGHT_ERROR
    ax[4].set_ylim(max(-lim, np.nanmin(1e3 * series["height_err"][sel]) - 5), min(lim, np.nanmax(1e3 * series["height_err"][sel]) + 5))
    contact = series["in_contact"][sel]
    labels = ["L toe l", "L toe r", "L heel l", "L heel r", "R toe l", "R toe r", "R heel l", "R heel r"]
    for c in range(8):
        on = contact[:, c]
        ax[5].fill_between(ts, c - 0.4, c + 0.4, where=on, step="post", color="tab:blue" if c < 4 else "tab:orange", lw=0)
    ax[5].set_yticks(range(8), labels, fontsize=7)
    ax[5].set_ylabel("in contact")
    ax[5].set_xlabel("time [s]")
    for n, k in enumerate(series["landed"], 1):
        for a in ax:
            a.axvline(t[k], color="tab:green", lw=0.6, alpha=0.6)
        ax[0].text(t[k], 2.2, str(n), fontsize=7, color="tab:green", ha="center")
    if series["fall_k"] is not None:
        for a in ax:
            a.axvline(t[series["fall_k"]], color="tab:red", lw=1.5)
        ax[0].text(t[series["fall_k"]], 1.0, f" fall: {fall_step_text(metrics)}, {metrics['fall_state']}", color="tab:red",
                   fontsize=9)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"{metrics['scenario']}: step by step ({metrics['steps_completed']}/{metrics['steps_planned']} landed; "
                 f"green: landed steps)")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "steps.png"), dpi=100)
    plt.close(fig)


def table(m):
    def fmt(v, unit="", digits=3):
        if v is None:
            return "n/a"
        if isinstance(v, bool):
            return "yes" if v else "no"
        return f"{v:.{digits}g}{unit}" if isinstance(v, float) else f"{v}{unit}"
    rows = [
        ("scenario", m["scenario"]),
        ("fell", fmt(m["fell"]) + (f" (t = {m['fall_time_s']} s, {fall_step_text(m)}, {m['fall_state']})" if m["fell"] else "")),
        ("steps", f"{m['steps_completed']}/{m['steps_planned']}"
                  + (" (the run ended mid-walk, not fallen: see its duration)"
                     if not m["fell"] and m["steps_completed"] < m["steps_planned"] else "")),
        ("s per 10 steps", fmt(m["seconds_per_10_steps"], " s")),
        ("CoM height error max / rms", f"{fmt(m['com_height_error_max_m'], ' m')} / {fmt(m['com_height_error_rms_m'], ' m')}"),
        ("touchdown error mean / max", f"{fmt(m['touchdown_error_mm_mean'], ' mm')} / {fmt(m['touchdown_error_mm_max'], ' mm')}"),
        ("ICP error at single support mean / max", f"{fmt(m['icp_error_at_single_support_mm_mean'], ' mm')} / "
                                                   f"{fmt(m['icp_error_at_single_support_mm_max'], ' mm')}"),
        ("toes-only stance fraction", fmt(m["toe_only_stance_fraction"])),
        ("non-foot contacts", fmt(m["non_foot_contacts"])),
        ("non-foot penetration max / time", f"{fmt(m['non_foot_penetration_max_mm'], ' mm')} / "
                                            f"{fmt(m['non_foot_penetration_seconds'], ' s')}"
                                            + (f" ({', '.join(m['non_foot_penetration_links'])})" if m["non_foot_penetration_links"] else "")),
        ("joint-limit impacts / fastest", f"{fmt(m['joint_limit_impacts'])} / {fmt(m['joint_limit_impact_speed_max'], ' rad/s')}"
                                          + (f" ({', '.join(m['joint_limit_impact_joints'])})"
                                             if m["joint_limit_impact_joints"] else "")),
        ("sim / wall", f"{fmt(m['sim_seconds'], ' s')} / {fmt(m['wall_seconds'], ' s')} "
                       f"(realtime factor {fmt(m['realtime_factor'])})"),
        ("controller tick p50 / p99", f"{fmt(m['controller_tick_us_p50'], ' us')} / {fmt(m['controller_tick_us_p99'], ' us')}"),
        ("ticks / missed", f"{m['ticks']} / {m['missed_ticks']}"
                           + (f" (the last of {m['runs_in_recording']} runs in the recording)"
                              if (m.get("runs_in_recording") or 1) > 1 else "")
                           + (f"; {m['samples_not_recorded']} samples not recorded (the recorder fell behind)"
                              if m.get("samples_not_recorded") else "")),
    ]
    w = max(len(r[0]) for r in rows)
    return "\n".join(f"  {k.ljust(w)}  {v}" for k, v in rows)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="run directory (with recording.mcap) or a recording")
    p.add_argument("--out", help="directory for metrics.json and plots/ (default: beside the recording)")
    p.add_argument("--scenario", help="scenario name for metrics.json (default: from the run directory name)")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--quiet", action="store_true", help="no table on stdout")
    a = p.parse_args(argv)
    recording = os.path.join(a.run, "recording.mcap") if os.path.isdir(a.run) else a.run
    if not os.path.isfile(recording):
        print(f"deploy/analyze: expected a recording at {recording}, found none", file=sys.stderr)
        return 2
    out = a.out or os.path.dirname(os.path.abspath(recording))
    scenario = a.scenario
    if not scenario:
        base = os.path.basename(os.path.dirname(os.path.abspath(recording)))
        parts = base.split("-", 2)
        scenario = parts[2] if len(parts) == 3 and parts[0].isdigit() else base
    try:
        metrics, series = analyze(recording, scenario)
    except AnalysisError as e:
        print(f"deploy/analyze: {e}", file=sys.stderr)
        return 2
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "metrics.json"), "w") as f:
        json.dump(metrics, f, indent=2)
        f.write("\n")
    if not a.no_plots:
        plot(series, metrics, os.path.join(out, "plots"))
        plot_steps(series, metrics, os.path.join(out, "plots"))
    if not a.quiet:
        print(table(metrics))
        print(f"  wrote {os.path.join(out, 'metrics.json')}" + ("" if a.no_plots else f" and {os.path.join(out, 'plots')}/*.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
