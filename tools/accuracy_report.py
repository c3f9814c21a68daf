#!/usr/bin/env python3
"""Accuracy report: renders studio takes of several CMU clips (4 cameras,
640x480, 30 fps), runs `hullcap run` on each at the given grids, clean and
noisy, and writes a Markdown table per clip and per joint.

Usage: tools/accuracy_report.py [--hullcap build/hullcap] [--clips DIR]
           [--out docs/accuracy.md] [--work /tmp/hullcap_accuracy]
           [--grids 128,64] [--noise 0,4] [--seconds 10]
Needs the CMU clips (default: ../shared/data/cmu_mocap_bvh next to the repo).
"""
import argparse
import json
import os
import subprocess
import sys
import time

JOINTS = ["head_top", "neck", "pelvis", "shoulder_l", "shoulder_r", "elbow_l", "elbow_r",
          "hand_l", "hand_r", "hip_l", "hip_r", "knee_l", "knee_r", "foot_l", "foot_r"]
CLIPS = ["mb/06_14.bvh", "mb/05_02.bvh", "mb/01_01.bvh", "mb/12_03.bvh", "mb/06_08.bvh",
         "max/131_03.bvh", "daz/02_02.bvh", "daz/05_14.bvh", "daz/16_15.bvh", "daz/13_32.bvh"]


def held_out(clips_dir):
    """Every BVH clip under clips_dir that the report's CLIPS do not name."""
    found = []
    for root, _, files in os.walk(clips_dir):
        for f in files:
            if f.endswith(".bvh"):
                rel = os.path.relpath(os.path.join(root, f), clips_dir)
                if rel not in CLIPS:
                    found.append(rel)
    return sorted(found)


def has_estimate(ev):
    """Whether a clip's eval has any estimate (eval writes MPJPE 0 for none)."""
    return ev["pck100"] > 0 or ev["mpjpe_mm"] > 0


def clip_row(r, fps=True):
    """One row of a per-clip table."""
    e = r["eval"]
    mp = f"{e['mpjpe_mm']:.1f}" if has_estimate(e) else "no estimate"
    row = (f"| {r['clip']} | {r['noise']:g} | {r['grid']} | {mp} | "
           f"{100*e['pck50']:.1f}% | {100*e['pck100']:.1f}% | {e['lost_frames']}/{e['frames']} | "
           f"{e['longest_lost_s']:.2f} |")
    return row + (f" {r['fps']:.1f} |\n" if fps else "\n")


def run(cmd, quiet=False):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        if quiet:
            return None
        sys.stderr.write(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}\n")
        return None
    return r.stdout


def main():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser()
    ap.add_argument("--hullcap", default=os.path.join(here, "build", "hullcap"))
    ap.add_argument("--clips", default=os.path.join(here, "..", "shared", "data", "cmu_mocap_bvh"))
    ap.add_argument("--out", default=os.path.join(here, "docs", "accuracy.md"))
    ap.add_argument("--work", default="/tmp/hullcap_accuracy")
    ap.add_argument("--grids", default="128,64")
    ap.add_argument("--noise", default="0,4")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--only", default="", help="comma-separated subset of clips")
    ap.add_argument("--held-out-grids", default="128",
                    help="grids for the held-out clips (every other clip under --clips); '' = none")
    ap.add_argument("--rig-yaws", default="45",
                    help="the clips again, clean, with the rig turned by these degrees "
                         "(`hullcap studio --rig-yaw`); '' = none")
    ap.add_argument("--yaw-grids", default="128,64", help="grids for the turned rigs")
    a = ap.parse_args()
    clips = a.only.split(",") if a.only else CLIPS
    grids = [int(g) for g in a.grids.split(",")]
    noises = [float(n) for n in a.noise.split(",")]
    frames = int(a.seconds * 30)
    rows = measure(a, clips, grids, noises, frames)
    ho_grids = [int(g) for g in a.held_out_grids.split(",") if g]
    ho_rows = measure(a, held_out(a.clips), ho_grids, noises, frames) if ho_grids and not a.only else []
    yaw_grids = [int(g) for g in a.yaw_grids.split(",") if g]
    yaw_rows = []
    for yaw in (float(y) for y in a.rig_yaws.split(",") if y):
        yaw_rows += measure(a, clips, yaw_grids, [0.0], frames, yaw)
    write(a, rows, grids, noises, ho_rows, ho_grids, yaw_rows, yaw_grids)
    print(f"wrote {a.out}")


def take_name(clip, noise, yaw=0.0):
    """The take folder's name in WORK (shared with accuracy_diag.py)."""
    return f"{clip.replace('/', '_')}_n{noise:g}" + (f"_yaw{yaw:g}" if yaw else "")


def measure(a, clips, grids, noises, frames, yaw=0.0):
    rows = []
    for clip in clips:
        bvh = os.path.join(a.clips, clip)
        if not os.path.exists(bvh):
            sys.stderr.write(f"skip {clip}: {bvh} not found\n")
            continue
        for noise in noises:
            take = os.path.join(a.work, take_name(clip, noise, yaw))
            if not os.path.exists(os.path.join(take, "take.json")):
                studio = [a.hullcap, "studio", "--out", take, "--motion", bvh, "--noise", str(noise)]
                if yaw:
                    studio += ["--rig-yaw", f"{yaw:g}"]
                # A clip shorter than --seconds is rendered whole (studio's default).
                if run(studio + ["--frames", str(frames)], quiet=True) is None and run(studio) is None:
                    continue
            for grid in grids:
                out = take + f"_g{grid}"
                t0 = time.time()
                stdout = run([a.hullcap, "run", "--take", take, "--out", out, "--grid", str(grid),
                              "--no-progress"])
                if stdout is None:
                    continue
                js = os.path.join(out, "eval.json")
                run([a.hullcap, "eval", "--truth", os.path.join(take, "truth.jsonl"),
                     "--poses", os.path.join(out, "poses.jsonl"), "--json", js])
                with open(js) as f:
                    ev = json.load(f)
                with open(os.path.join(out, "summary.json")) as f:
                    summ = json.load(f)
                rows.append({"clip": clip, "noise": noise, "grid": grid, "eval": ev,
                             "fps": summ["fps"], "wall": time.time() - t0, "yaw": yaw})
                print(f"{clip} noise={noise:g} grid={grid} yaw={yaw:g}: mpjpe={ev['mpjpe_mm']:.1f} mm "
                      f"pck100={ev['pck100']:.3f} lost={ev['lost_frames']} fps={summ['fps']:.1f}",
                      flush=True)
    return rows


def summary_table(f, rows, grids, noises):
    """Mean MPJPE (clips with estimates), mean PCK@100 and the longest loss per grid and noise."""
    f.write("\n| grid | noise | clips | MPJPE mm (clips with estimates) | PCK@100 | longest loss s |\n")
    f.write("|---|---|---|---|---|---|\n")
    for grid in grids:
        for noise in noises:
            sel = [r for r in rows if r["grid"] == grid and r["noise"] == noise]
            est = [r for r in sel if has_estimate(r["eval"])]
            if not est:
                continue
            mp = sum(r["eval"]["mpjpe_mm"] for r in est) / len(est)
            pck = sum(r["eval"]["pck100"] for r in sel) / len(sel)
            ll = max(r["eval"]["longest_lost_s"] for r in sel)
            f.write(f"| {grid} | {noise:g} | {len(est)} of {len(sel)} | **{mp:.1f}** | "
                    f"{100*pck:.1f}% | {ll:.2f} |\n")


def write_yaw(f, rows, yaw_rows, yaw_grids):
    for yaw in sorted({r["yaw"] for r in yaw_rows}):
        sel = [r for r in yaw_rows if r["yaw"] == yaw]
        f.write(f"\n## The rig turned {yaw:g} degrees\n\n"
                f"The clips above, clean, rendered with `hullcap studio --rig-yaw {yaw:g}`: the "
                "same four cameras turned about the vertical, so that a performer who faced "
                "one camera faces between two. The clips' performers mostly face along the "
                "world's x axis, i.e. towards a camera of the unturned rig; a user's performer "
                "faces anywhere. The unturned rig's figures for the same clips (first table) are "
                "summarised after this one's, and compared per joint.\n\n")
        f.write("| clip | noise | grid | MPJPE mm | PCK@50 | PCK@100 | lost frames | longest loss s |\n")
        f.write("|---|---|---|---|---|---|---|---|\n")
        for r in sel:
            f.write(clip_row(r, fps=False))
        f.write(f"\nTurned {yaw:g} degrees:\n")
        summary_table(f, sel, yaw_grids, [0.0])
        f.write("\nUnturned:\n")
        summary_table(f, rows, yaw_grids, [0.0])
        for grid in yaw_grids:
            turned = [r for r in sel if r["grid"] == grid and has_estimate(r["eval"])]
            plain = [r for r in rows if r["grid"] == grid and r["noise"] == 0 and
                     has_estimate(r["eval"])]
            if not turned or not plain:
                continue
            f.write(f"\nPer joint, grid {grid}, clean (MPJPE mm, mean over clips):\n\n"
                    f"| joint | unturned | turned {yaw:g} |\n|---|---|---|\n")
            for j in JOINTS:
                u = sum(r["eval"]["joints"][j]["mpjpe_mm"] for r in plain) / len(plain)
                t = sum(r["eval"]["joints"][j]["mpjpe_mm"] for r in turned) / len(turned)
                f.write(f"| {j} | {u:.0f} | {t:.0f} |\n")


def write(a, rows, grids, noises, ho_rows, ho_grids, yaw_rows=(), yaw_grids=()):
    with open(a.out, "w") as f:
        f.write("# Accuracy against the studio's truth\n\n")
        f.write(f"Generated by `tools/accuracy_report.py` ({time.strftime('%Y-%m-%d')}): each clip "
                f"rendered by `hullcap studio` ({a.seconds:g} s at 30 fps incl. 1 s warm-up, or the whole clip if shorter, 4 cameras, "
                "640x480, JPEG q95), replayed by `hullcap run --take`, scored by `hullcap eval`. "
                "MPJPE over frames with an estimate; PCK over all frames (a frame without an "
                "estimate is a miss); lost = frames whose state is not `tracking`. Where the "
                "paper's heuristics fail on these clips and what was changed: "
                "[actors/tracking/README.md](../actors/tracking/README.md) (\"Third round\" to \"Twelfth round\").\n\n")
        f.write("## Per clip\n\n| clip | noise | grid | MPJPE mm | PCK@50 | PCK@100 | lost frames | longest loss s | fps |\n")
        f.write("|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(clip_row(r))
        for grid in grids:
            for noise in noises:
                sel = [r for r in rows if r["grid"] == grid and r["noise"] == noise]
                if not sel:
                    continue
                f.write(f"\n## Per joint, grid {grid}, noise {noise:g} (MPJPE mm, mean over clips)\n\n")
                f.write("| joint | " + " | ".join(r["clip"] for r in sel) + " | mean |\n")
                f.write("|---|" + "---|" * (len(sel) + 1) + "\n")
                for j in JOINTS:
                    vals = [r["eval"]["joints"][j]["mpjpe_mm"] for r in sel]
                    f.write(f"| {j} | " + " | ".join(f"{v:.0f}" for v in vals) +
                            f" | {sum(vals)/len(vals):.1f} |\n")
                mean = sum(r["eval"]["mpjpe_mm"] for r in sel) / len(sel)
                f.write(f"| **all** | " + " | ".join(f"{r['eval']['mpjpe_mm']:.0f}" for r in sel) +
                        f" | **{mean:.1f}** |\n")
        if yaw_rows:
            write_yaw(f, rows, yaw_rows, yaw_grids)
        if not ho_rows:
            return
        f.write("\n## Held-out clips\n\n"
                "Every other clip in the shared CMU set, rendered and scored the same way. The "
                "tracker's constants were tuned on the clips above only; these were first run in "
                "the ninth round, where their failures (fast spins, a dance hold, a sudden turn) "
                "led to its changes. A clip without any estimate (the person never in the "
                "initialisation pose inside the volume) has no MPJPE and is left out of that "
                "mean; it counts in the PCK mean as 0.\n\n")
        f.write("| clip | noise | grid | MPJPE mm | PCK@50 | PCK@100 | lost frames | longest loss s |\n")
        f.write("|---|---|---|---|---|---|---|---|\n")
        for r in ho_rows:
            f.write(clip_row(r, fps=False))
        summary_table(f, ho_rows, ho_grids, noises)


if __name__ == "__main__":
    main()
