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
    h = e.get("heading_deg", {})
    hd = f"{h['median']:.0f} / {h['p90']:.0f}" if h.get("frames") else "–"
    row = (f"| {r['clip']} | {r['noise']:g} | {r['grid']} | {mp} | "
           f"{100*e['pck50']:.1f}% | {100*e['pck100']:.1f}% | {e['lost_frames']}/{e['frames']} | "
           f"{e['longest_lost_s']:.2f} | {hd} |")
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
    ap.add_argument("--rigs", default="4@45,6@0,6@30,8@0,8@22.5",
                    help="the clips again, clean, on other rigs: CAMERAS@YAW, the yaw in degrees "
                         "(`hullcap studio --cameras N --rig-yaw YAW`); '' = none")
    ap.add_argument("--rig-grids", default="128", help="grids for the other rigs")
    ap.add_argument("--no-single-pass", dest="single_pass", action="store_false",
                    help="skip the replays without the body pass (hullcap run --no-body-pass)")
    a = ap.parse_args()
    clips = a.only.split(",") if a.only else CLIPS
    grids = [int(g) for g in a.grids.split(",")]
    noises = [float(n) for n in a.noise.split(",")]
    frames = int(a.seconds * 30)
    rows = measure(a, clips, grids, noises, frames)
    # The same replays without the body pass: what a live run of these takes gives.
    live_rows = (measure(a, clips, grids, noises, frames, extra=["--no-body-pass"],
                         suffix="_single") if a.single_pass else [])
    ho_grids = [int(g) for g in a.held_out_grids.split(",") if g]
    ho_rows = measure(a, held_out(a.clips), ho_grids, noises, frames) if ho_grids and not a.only else []
    rig_grids = [int(g) for g in a.rig_grids.split(",") if g]
    rig_rows = []
    for spec in (r for r in a.rigs.split(",") if r):
        cams, _, yaw = spec.partition("@")
        rig_rows += measure(a, clips, rig_grids, [0.0], frames, float(yaw or 0), int(cams))
    write(a, rows, grids, noises, ho_rows, ho_grids, rig_rows, rig_grids, live_rows)
    print(f"wrote {a.out}")


def take_name(clip, noise, yaw=0.0, cameras=4):
    """The take folder's name in WORK (shared with accuracy_diag.py)."""
    return (f"{clip.replace('/', '_')}_n{noise:g}" + (f"_yaw{yaw:g}" if yaw else "") +
            (f"_c{cameras}" if cameras != 4 else ""))


def measure(a, clips, grids, noises, frames, yaw=0.0, cameras=4, extra=(), suffix=""):
    rows = []
    for clip in clips:
        bvh = os.path.join(a.clips, clip)
        if not os.path.exists(bvh):
            sys.stderr.write(f"skip {clip}: {bvh} not found\n")
            continue
        for noise in noises:
            take = os.path.join(a.work, take_name(clip, noise, yaw, cameras))
            if not os.path.exists(os.path.join(take, "take.json")):
                studio = [a.hullcap, "studio", "--out", take, "--motion", bvh, "--noise", str(noise)]
                studio += ["--cameras", str(cameras)] + (["--rig-yaw", f"{yaw:g}"] if yaw else [])
                # A clip shorter than --seconds is rendered whole (studio's default).
                if run(studio + ["--frames", str(frames)], quiet=True) is None and run(studio) is None:
                    continue
            for grid in grids:
                out = take + f"_g{grid}{suffix}"
                t0 = time.time()
                stdout = run([a.hullcap, "run", "--take", take, "--out", out, "--grid", str(grid),
                              "--no-progress", *extra])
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
                             "fps": summ["fps"], "wall": time.time() - t0, "yaw": yaw,
                             "cameras": cameras})
                print(f"{clip} noise={noise:g} grid={grid} cameras={cameras} yaw={yaw:g}: mpjpe={ev['mpjpe_mm']:.1f} mm "
                      f"pck100={ev['pck100']:.3f} lost={ev['lost_frames']} fps={summ['fps']:.1f}",
                      flush=True)
    return rows


def summary_cells(sel):
    """'clips | MPJPE | PCK@100 | longest loss' cells of a set of rows, and the rows with
    estimates; None when none has one. MPJPE over the clips with estimates, PCK over all."""
    est = [r for r in sel if has_estimate(r["eval"])]
    if not est:
        return None
    mp = sum(r["eval"]["mpjpe_mm"] for r in est) / len(est)
    pck = sum(r["eval"]["pck100"] for r in sel) / len(sel)
    ll = max(r["eval"]["longest_lost_s"] for r in sel)
    return f"{len(est)} of {len(sel)} | **{mp:.1f}** | {100*pck:.1f}% | {ll:.2f}", est


def summary_table(f, rows, grids, noises):
    """Mean MPJPE (clips with estimates), mean PCK@100 and the longest loss per grid and noise."""
    f.write("\n| grid | noise | clips | MPJPE mm (clips with estimates) | PCK@100 | longest loss s |\n")
    f.write("|---|---|---|---|---|---|\n")
    for grid in grids:
        for noise in noises:
            cells = summary_cells([r for r in rows if r["grid"] == grid and r["noise"] == noise])
            if cells:
                f.write(f"| {grid} | {noise:g} | {cells[0]} |\n")


def rig_selection(rows, rig_rows, grid, cams, yaw):
    """The clean rows of one rig at one grid (the 4-camera unturned rig's from the main rows)."""
    src = rows if (cams, yaw) == (4, 0.0) else rig_rows
    return [r for r in src if r["grid"] == grid and r["noise"] == 0 and
            r.get("cameras", 4) == cams and r.get("yaw", 0.0) == yaw]


def write_rigs(f, rows, rig_rows, rig_grids):
    rigs = sorted({(r["cameras"], r["yaw"]) for r in rig_rows})
    f.write("\n## Other rigs: more cameras, and the performer facing between two\n\n"
            "The clips above, clean, rendered on other rigs (`hullcap studio --cameras N "
            "--rig-yaw YAW`: the ring of N cameras turned YAW degrees about the vertical). "
            "The clips' performers mostly face along the world's x axis, i.e. towards cam0 of "
            "an unturned rig; turned by half the cameras' spacing, the rig has the performer "
            "facing between two cameras, where the hull is worst (the gaps between the legs "
            "and between the arms and the torso are seen by no camera). A user's performer "
            "faces anywhere. The tracker's constants were tuned on the 4-camera unturned rig.\n\n")
    f.write("| cameras | rig turned | grid | clips | MPJPE mm (clips with estimates) | PCK@100 | "
            "longest loss s | heading ° (mean of the clips' medians) |\n"
            "|---|---|---|---|---|---|---|---|\n")
    cols = [(4, 0.0)] + rigs
    for grid in rig_grids:
        for cams, yaw in cols:
            cells = summary_cells(rig_selection(rows, rig_rows, grid, cams, yaw))
            if not cells:
                continue
            hs = [r["eval"]["heading_deg"]["median"] for r in cells[1]
                  if r["eval"].get("heading_deg", {}).get("frames")]
            hd = f"{sum(hs) / len(hs):.1f}" if hs else "–"
            f.write(f"| {cams} | {yaw:g}° | {grid} | {cells[0]} | {hd} |\n")
    for grid in rig_grids:
        sels = [[r for r in rig_selection(rows, rig_rows, grid, cams, yaw)
                 if has_estimate(r["eval"])] for cams, yaw in cols]
        if not all(sels):
            continue
        f.write(f"\nPer joint, grid {grid}, clean (MPJPE mm, mean over clips; cameras @ turn):\n\n"
                "| joint | " + " | ".join(f"{c} @ {y:g}°" for c, y in cols) + " |\n"
                "|---|" + "---|" * len(cols) + "\n")
        for j in JOINTS:
            f.write(f"| {j} | " + " | ".join(
                f"{sum(r['eval']['joints'][j]['mpjpe_mm'] for r in sel) / len(sel):.0f}"
                for sel in sels) + " |\n")
        f.write("\nPer clip, grid {}, clean (MPJPE mm / PCK@100):\n\n".format(grid) +
                "| clip | " + " | ".join(f"{c} @ {y:g}°" for c, y in cols) + " |\n"
                "|---|" + "---|" * len(cols) + "\n")
        for clip in [r["clip"] for r in sels[0]]:
            cells = []
            for sel in sels:
                m = [r for r in sel if r["clip"] == clip]
                cells.append(f"{m[0]['eval']['mpjpe_mm']:.1f} / {100*m[0]['eval']['pck100']:.0f}%"
                             if m else "–")
            f.write(f"| {clip} | " + " | ".join(cells) + " |\n")


def write_single_pass(f, rows, live_rows, grids, noises):
    f.write("\n## Single pass (as a live run)\n\n"
            "`hullcap run --take` first replays a take's opening frames to measure the performer "
            "(the body pass: stature, shoulders, arm and leg lengths, crotch over a track's refine "
            "frames), then replays the whole take with that body from each track's first frame. "
            "A live run cannot look ahead: its tracks start from the fixed ratios and measure "
            "the body over their first 30 frames. These are the report's clips replayed that way "
            "(`hullcap run --no-body-pass`), beside the figures above.\n\n"
            "| grid | noise | clips | MPJPE mm, single pass | PCK@100 | longest loss s | "
            "MPJPE mm, with the body pass |\n|---|---|---|---|---|---|---|\n")
    for grid in grids:
        for noise in noises:
            sel = [r for r in live_rows if r["grid"] == grid and r["noise"] == noise]
            both = [r for r in rows if r["grid"] == grid and r["noise"] == noise]
            cells, two = summary_cells(sel), summary_cells(both)
            if cells and two:
                mp = sum(r["eval"]["mpjpe_mm"] for r in two[1]) / len(two[1])
                f.write(f"| {grid} | {noise:g} | {cells[0]} | {mp:.1f} |\n")
    f.write("\nPer clip (MPJPE mm, single pass → with the body pass):\n\n"
            "| clip | " + " | ".join(f"{g}³ n{n:g}" for g in grids for n in noises) + " |\n"
            "|---|" + "---|" * (len(grids) * len(noises)) + "\n")
    for clip in dict.fromkeys(r["clip"] for r in live_rows):
        cells = []
        for g in grids:
            for n in noises:
                m = [r for r in live_rows if (r["clip"], r["grid"], r["noise"]) == (clip, g, n)]
                b = [r for r in rows if (r["clip"], r["grid"], r["noise"]) == (clip, g, n)]
                cells.append(f"{m[0]['eval']['mpjpe_mm']:.1f} → {b[0]['eval']['mpjpe_mm']:.1f}"
                             if m and b else "–")
        f.write(f"| {clip} | " + " | ".join(cells) + " |\n")


def write(a, rows, grids, noises, ho_rows, ho_grids, rig_rows=(), rig_grids=(), live_rows=()):
    with open(a.out, "w") as f:
        f.write("# Accuracy against the studio's truth\n\n")
        f.write(f"Generated by `tools/accuracy_report.py` ({time.strftime('%Y-%m-%d')}): each clip "
                f"rendered by `hullcap studio` ({a.seconds:g} s at 30 fps incl. 1 s warm-up, or the whole clip if shorter, 4 cameras, "
                "640x480, JPEG q95), replayed by `hullcap run --take` (with its body pass; single-pass figures below), scored by `hullcap eval`. "
                "MPJPE over frames with an estimate; PCK over all frames (a frame without an "
                "estimate is a miss); lost = frames whose state is not `tracking`. Where the "
                "paper's heuristics fail on these clips and what was changed: "
                "[actors/tracking/README.md](../actors/tracking/README.md) (\"Third round\" to \"Twenty-ninth round\").\n\n")
        f.write("## Per clip\n\nheading °: the body's heading error on the floor, median / p90 over the "
                "frames (`hullcap eval`).\n\n"
                "| clip | noise | grid | MPJPE mm | PCK@50 | PCK@100 | lost frames | longest loss s | "
                "heading ° | fps |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(clip_row(r))
        f.write("\nMeans over the clips:\n")
        summary_table(f, rows, grids, noises)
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
        if live_rows:
            write_single_pass(f, rows, live_rows, grids, noises)
        if rig_rows:
            write_rigs(f, rows, rig_rows, rig_grids)
        if not ho_rows:
            return
        f.write("\n## Held-out clips\n\n"
                "Every other clip in the shared CMU set, rendered and scored the same way. The "
                "tracker's constants were tuned on the clips above only; these were first run in "
                "the ninth round, where their failures (fast spins, a dance hold, a sudden turn) "
                "led to its changes. A clip without any estimate (the person never in the "
                "initialisation pose inside the volume) has no MPJPE and is left out of that "
                "mean; it counts in the PCK mean as 0.\n\n")
        f.write("| clip | noise | grid | MPJPE mm | PCK@50 | PCK@100 | lost frames | longest loss s | "
                "heading ° |\n")
        f.write("|---|---|---|---|---|---|---|---|---|\n")
        for r in ho_rows:
            f.write(clip_row(r, fps=False))
        summary_table(f, ho_rows, ho_grids, noises)


if __name__ == "__main__":
    main()
