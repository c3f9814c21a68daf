#!/usr/bin/env python3
"""Tracker diagnostics on the accuracy clips (tools/accuracy_report.py's takes).

  tools/accuracy_diag.py run TAG [--grid 128] [--noise 0] [--set name=value ...] [--log]
                                 [--clip-set report|held-out] [--rig-yaw DEG]
                                 [--cameras N]
      replays the clips with tracker options (`hullcap run --tracker-set`), writes
      WORK/diag/TAG_g<grid>_n<noise>/<clip>/, prints MPJPE per clip, per joint, mean.
      The clips are the report's (default), or every other clip under --clips
      (held-out: a check that a change tuned on the report's clips carries over;
      written to WORK/diag/TAG-ho_...)
  tools/accuracy_diag.py bias OUT [--clip SUBSTR]
      per joint: median and 90th-percentile error, the mean signed error in the
      truth's body frame (f = forward, l = subject's left, u = up) and the mean
      error left once that bias is removed (mm)
  tools/accuracy_diag.py offsets OUT
      per clip: the MPJPE, and what is left of it once each joint's mean error
      over the clip (in the truth's body frame) is removed: how much of the error
      is a constant offset per performer and skeleton rather than per frame (mm)
  tools/accuracy_diag.py tail OUT
      per clip and joint, the share of in-volume frames whose error is over 100 mm
      (or that have no estimate): where PCK@100 is lost
  tools/accuracy_diag.py frames OUT CLIP JOINT[,JOINT...] [--step 5]
      per frame: state, error, truth and estimate of the joints
  tools/accuracy_diag.py elbows OUT
      per clip: the elbows' error, its distance off the circle of the estimate's
      own arm lengths about its shoulder and hand and along that circle, how far
      that circle (the same lengths) about the truth's shoulder and hand misses
      the truth's elbow, and the lengths' signed errors (mm)

OUT is a folder written by `run`. Frames whose truth is outside the volume are
skipped, as `hullcap eval` does. Takes are rendered on first use into WORK
(default /tmp/hullcap_accuracy, shared with accuracy_report.py).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(HERE, "tools"))
from accuracy_report import CLIPS, JOINTS, has_estimate, held_out, take_name  # noqa: E402


def take_dir(work, clip, noise, yaw=0.0, cameras=4):
    return os.path.join(work, take_name(clip, noise, yaw, cameras))


def render(hullcap, clips_dir, work, clip, noise, seconds, yaw=0.0, cameras=4):
    take = take_dir(work, clip, noise, yaw, cameras)
    if os.path.exists(os.path.join(take, "take.json")):
        return take
    cmd = [hullcap, "studio", "--out", take, "--motion", os.path.join(clips_dir, clip),
           "--noise", str(noise), "--cameras", str(cameras)] + (
               ["--rig-yaw", f"{yaw:g}"] if yaw else [])
    # A clip shorter than the request is rendered whole, as accuracy_report.py does.
    if subprocess.run(cmd + ["--frames", str(int(seconds * 30))], capture_output=True).returncode:
        subprocess.run(cmd, capture_output=True, check=True)
    return take


def cmd_run(a):
    # TAG_g<grid>_n<noise>[_yaw<deg>][_c<n>]: take_name of no clip starts with "_".
    # The held-out clips go to TAG-ho_...: one folder holds one clip set.
    tag = a.tag if a.clip_set == "report" else f"{a.tag}-ho"
    out_root = os.path.join(a.work, "diag",
                            f"{tag}_g{a.grid}" + take_name("", a.noise, a.rig_yaw, a.cameras))

    def one(clip):
        take = render(a.hullcap, a.clips, a.work, clip, a.noise, a.seconds, a.rig_yaw,
                      a.cameras)
        out = os.path.join(out_root, clip.replace("/", "_"))
        cmd = [a.hullcap, "run", "--take", take, "--out", out, "--grid", str(a.grid),
               "--no-progress", "--threads", "1"]
        for s in a.set:
            cmd += ["--tracker-set", s]
        if a.log:
            cmd.append("--tracker-log")
        if a.no_body_pass:
            cmd.append("--no-body-pass")
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode:
            sys.exit(f"{' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
        js = os.path.join(out, "eval.json")
        subprocess.run([a.hullcap, "eval", "--truth", os.path.join(take, "truth.jsonl"), "--poses",
                        os.path.join(out, "poses.jsonl"), "--json", js], capture_output=True,
                       check=True)
        with open(js) as f:
            return clip, json.load(f)

    clips = CLIPS if a.clip_set == "report" else held_out(a.clips)
    with ThreadPoolExecutor(a.jobs) as ex:
        res = list(ex.map(one, clips))
    for clip, ev in res:
        print(f"{clip:16s} {ev['mpjpe_mm']:6.1f}  pck100={ev['pck100']:.3f} "
              f"lost={ev['lost_frames']}")
    # A clip with no estimate at all has no MPJPE (eval's 0): it counts in
    # the PCK mean (as 0) but not in the MPJPE means.
    est = [(c, ev) for c, ev in res if has_estimate(ev)]
    n, m = len(res), max(1, len(est))
    print("joints: " + " ".join(
        f"{j}={sum(ev['joints'][j]['mpjpe_mm'] for _, ev in est) / m:.0f}" for j in JOINTS))
    print(f"MEAN {a.tag} g{a.grid} n{a.noise:g}: {sum(ev['mpjpe_mm'] for _, ev in est) / m:.2f} mm "
          f"pck100={sum(ev['pck100'] for _, ev in res) / n:.3f}"
          f"{'' if len(est) == n else f' ({n - len(est)} clip(s) without estimates)'}  -> {out_root}")


def sub(p, q):
    return [p[i] - q[i] for i in range(3)]


def dot(p, q):
    return sum(p[i] * q[i] for i in range(3))


def norm(p):
    return math.sqrt(dot(p, p))


def unit(p):
    n = norm(p)
    return [x / n for x in p] if n > 0 else p


def cross(p, q):
    return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]


def pairs(out, work):
    """(clip folder name, truth record, pose record) of every in-volume frame."""
    # OUT ends in _n<noise>[_yaw<degrees>][_c<cameras>] (run's naming).
    m = re.search(r"_(n[0-9.]+(?:_yaw-?[0-9.]+)?(?:_c[0-9]+)?)$",
                  os.path.basename(os.path.normpath(out)))
    for name in sorted(os.listdir(out)):
        take = os.path.join(work, f"{name}_{m.group(1)}")
        with open(os.path.join(take, "truth.jsonl")) as f:
            truth = [json.loads(line) for line in f]
        with open(os.path.join(out, name, "poses.jsonl")) as f:
            poses = [json.loads(line) for line in f]
        for t, p in zip(truth, poses):
            if t.get("in_volume", True):
                yield name, t, p


def percentile(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))] if v else 0.0


def body_frame_errors(t, p):
    """Each joint's error (mm) in the truth's body frame: forward, subject's left, up."""
    T = t["joints"]
    up = unit(sub(T["neck"], T["pelvis"]))
    lat = sub(T["shoulder_l"], T["shoulder_r"])
    lat = unit([lat[i] - up[i] * dot(lat, up) for i in range(3)])
    fwd = cross(lat, up)
    out = {}
    for j in JOINTS:
        e = sub(p["joints"][j], T[j])
        out[j] = [1000 * dot(e, fwd), 1000 * dot(e, lat), 1000 * dot(e, up)]
    return out


def mean_vector(v):
    return [sum(e[i] for e in v) / len(v) for i in range(3)]


def cmd_bias(a):
    acc = {j: [] for j in JOINTS}
    for name, t, p in pairs(a.out, a.work):
        if (a.clip and a.clip not in name) or not p.get("joints"):
            continue
        for j, e in body_frame_errors(t, p).items():
            acc[j].append(e)
    print(f"{'joint':11s} {'med':>5s} {'p90':>5s} {'f':>6s} {'l':>6s} {'u':>6s} {'resid':>6s}  (mm)")
    for j in JOINTS:
        v = acc[j]
        if not v:
            continue
        n = [norm(e) for e in v]
        b = mean_vector(v)
        r = sum(norm(sub(e, b)) for e in v) / len(v)
        print(f"{j:11s} {percentile(n, 0.5):5.0f} {percentile(n, 0.9):5.0f} "
              f"{b[0]:6.0f} {b[1]:6.0f} {b[2]:6.0f} {r:6.0f}")


def cmd_offsets(a):
    # Per clip: the MPJPE, and the MPJPE left once each joint's mean error over
    # the clip (in the truth's body frame) is removed: the share of the error
    # that is a constant per performer and skeleton (body measurements, where a
    # skeleton puts its joints) rather than per frame.
    per = {}
    for name, t, p in pairs(a.out, a.work):
        if not p.get("joints"):
            continue
        c = per.setdefault(name, {j: [] for j in JOINTS})
        for j, e in body_frame_errors(t, p).items():
            c[j].append(e)
    joint_raw = {j: [] for j in JOINTS}
    joint_left = {j: [] for j in JOINTS}
    clip_raw, clip_left = [], []
    print(f"{'clip':16s} {'MPJPE':>7s} {'offsets removed':>16s}  (mm)")
    for name, c in per.items():
        raw, left = [], []
        for j, v in c.items():
            b = mean_vector(v)
            raw.append(sum(norm(e) for e in v) / len(v))
            left.append(sum(norm(sub(e, b)) for e in v) / len(v))
            joint_raw[j].append(raw[-1])
            joint_left[j].append(left[-1])
        clip_raw.append(sum(raw) / len(raw))
        clip_left.append(sum(left) / len(left))
        print(f"{name[:16]:16s} {clip_raw[-1]:7.1f} {clip_left[-1]:16.1f}")
    if clip_raw:
        print(f"{'mean':16s} {sum(clip_raw) / len(clip_raw):7.2f} "
              f"{sum(clip_left) / len(clip_left):16.2f}")
        print("per joint, mean over clips: " + " ".join(
            f"{j} {sum(joint_raw[j]) / len(joint_raw[j]):.0f}/"
            f"{sum(joint_left[j]) / len(joint_left[j]):.0f}" for j in JOINTS))


def cmd_tail(a):
    short = [j[:2] + j[-2:] for j in JOINTS]
    print(f"{'clip':16s} " + " ".join(f"{s:>5s}" for s in short))
    per, frames = {}, {}
    for name, t, p in pairs(a.out, a.work):
        c = per.setdefault(name, [0] * len(JOINTS))
        frames[name] = frames.get(name, 0) + 1
        for i, j in enumerate(JOINTS):
            if not p.get("joints") or norm(sub(p["joints"][j], t["joints"][j])) > 0.1:
                c[i] += 1
    total = [0] * len(JOINTS)
    for name, c in per.items():
        total = [x + y for x, y in zip(total, c)]
        print(f"{name[:16]:16s} " + " ".join(f"{100 * x / frames[name]:5.1f}" for x in c))
    n = sum(frames.values())
    print(f"{'all':16s} " + " ".join(f"{100 * x / n:5.1f}" for x in total))


def circle_nearest(s, h, la, lf, x):
    """The point nearest x on the circle of points la from s and lf from h."""
    d = norm(sub(h, s))
    u = [c / d for c in sub(h, s)]
    along = (d * d + la * la - lf * lf) / (2 * d)
    r = math.sqrt(max(0.0, la * la - along * along))
    c = [s[i] + u[i] * along for i in range(3)]
    v = sub(x, c)
    v = [v[i] - u[i] * dot(v, u) for i in range(3)]
    n = norm(v)
    return [c[i] + (v[i] / n * r if n > 1e-9 else 0.0) for i in range(3)]


def cmd_elbows(a):
    # Per clip (both sides): the elbow's error, split into its distance off the
    # circle of the estimate's own arm lengths about its shoulder and hand and
    # its distance along it; the miss of that circle about the truth's shoulder
    # and hand (the lengths' share); the lengths' signed errors.
    rows = {}
    for name, t, p in pairs(a.out, a.work):
        if p.get("state") != "tracking" or not p.get("joints"):
            continue
        for side in "lr":
            def g(rec, j):
                return rec["joints"][f"{j}_{side}"]
            se, ee, he = g(p, "shoulder"), g(p, "elbow"), g(p, "hand")
            st, et, ht = g(t, "shoulder"), g(t, "elbow"), g(t, "hand")
            la, lf = norm(sub(se, ee)), norm(sub(he, ee))
            if norm(sub(he, se)) < 1e-6 or norm(sub(ht, st)) < 1e-6:
                continue
            near = circle_nearest(se, he, la, lf, et)
            rows.setdefault(name, []).append([
                norm(sub(ee, et)), norm(sub(et, near)), norm(sub(ee, near)),
                norm(sub(et, circle_nearest(st, ht, la, lf, et))),
                la - norm(sub(st, et)), lf - norm(sub(ht, et))])
    head = ("error", "off", "along", "lengths", "d upper", "d lower")
    print(f"{'clip':16s} " + " ".join(f"{h:>8s}" for h in head) + "  (mm)")
    every = []
    for name, v in rows.items():
        every += v
        print(f"{name[:16]:16s} " + " ".join(
            f"{1000 * sum(r[i] for r in v) / len(v):8.1f}" for i in range(len(head))))
    if every:
        print(f"{'all':16s} " + " ".join(
            f"{1000 * sum(r[i] for r in every) / len(every):8.1f}" for i in range(len(head))))


def cmd_frames(a):
    joints = a.joints.split(",")
    for name, t, p in pairs(a.out, a.work):
        if name != a.clip or t["frame"] % a.step or not p.get("joints"):
            continue
        line = f"{t['frame']:4d} {p['state'][:5]:5s}"
        for j in joints:
            tt, pp = t["joints"][j], p["joints"][j]
            line += (f" | {j} {1000 * norm(sub(pp, tt)):5.0f} "
                     f"T({tt[0]:+.2f},{tt[1]:+.2f},{tt[2]:.2f}) O({pp[0]:+.2f},{pp[1]:+.2f},{pp[2]:.2f})")
        print(line)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hullcap", default=os.path.join(HERE, "build", "hullcap"))
    ap.add_argument("--clips", default=os.path.join(HERE, "..", "shared", "data", "cmu_mocap_bvh"))
    ap.add_argument("--work", default="/tmp/hullcap_accuracy")
    sp = ap.add_subparsers(dest="cmd", required=True)
    r = sp.add_parser("run")
    r.add_argument("tag")
    r.add_argument("--grid", type=int, default=128)
    r.add_argument("--noise", type=float, default=0)
    r.add_argument("--seconds", type=float, default=6.0)
    r.add_argument("--set", action="append", default=[], help="tracker option name=value")
    r.add_argument("--log", action="store_true", help="also write tracker.jsonl")
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--no-body-pass", action="store_true",
                   help="replay without the body pass (poses as a live run's)")
    r.add_argument("--clip-set", choices=["report", "held-out"], default="report")
    r.add_argument("--rig-yaw", type=float, default=0.0,
                   help="degrees the rig is turned (hullcap studio --rig-yaw); takes WORK/*_yaw<deg>")
    r.add_argument("--cameras", type=int, default=4, help="cameras of the rig; takes WORK/*_c<n>")
    b = sp.add_parser("bias")
    b.add_argument("out")
    b.add_argument("--clip", default="")
    o = sp.add_parser("offsets")
    o.add_argument("out")
    t = sp.add_parser("tail")
    t.add_argument("out")
    f = sp.add_parser("frames")
    f.add_argument("out")
    f.add_argument("clip", help="clip folder name, e.g. mb_05_02.bvh")
    f.add_argument("joints")
    f.add_argument("--step", type=int, default=5)
    e = sp.add_parser("elbows")
    e.add_argument("out")
    a = ap.parse_args()
    {"run": cmd_run, "bias": cmd_bias, "offsets": cmd_offsets, "tail": cmd_tail,
     "frames": cmd_frames, "elbows": cmd_elbows}[a.cmd](a)


if __name__ == "__main__":
    main()
