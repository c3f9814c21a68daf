#!/usr/bin/env bash
# cli_test.sh <case> <hullcap> <work dir>: one end-to-end case of the hullcap
# command line; exits non-zero with a message on the first failed expectation.
set -uo pipefail
case_name="$1" hc="$(realpath "$2")" work="$3"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

fail() { echo "FAIL [$case_name]: $*" >&2; exit 1; }
# expect_ok <log> <cmd...>: the command succeeds; its stdout goes to <log>.out
expect_ok() {
  local log="$1"; shift
  "$@" >"$log.out" 2>"$log.err"
  local rc=$?
  [[ $rc -eq 0 ]] || { cat "$log.err" >&2; fail "exit $rc from: $*"; }
}
# expect_error <pattern> <cmd...>: the command fails and stderr matches pattern
expect_error() {
  local pattern="$1"; shift
  if "$@" >err.out 2>err.log; then fail "succeeded but should fail: $*"; fi
  grep -Eq "$pattern" err.log || { cat err.log >&2; fail "stderr lacks /$pattern/ for: $*"; }
}
last_line_matches() {  # <file> <regex>
  local last; last="$(tail -n 1 "$1")"
  [[ "$last" =~ $2 ]] || fail "last line '$last' does not match /$2/"
}

num='[0-9]+(\.[0-9]+)?'
case "$case_name" in
  help)
    expect_ok top "$hc" --help
    for sub in run eval studio stress "bench carve" "bench segment"; do
      # shellcheck disable=SC2086
      expect_ok sub "$hc" $sub --help
      grep -q "Usage" sub.out || fail "no usage text for '$sub --help'"
    done
    ;;
  run_default)
    # The main job with no arguments: the built-in studio take.
    expect_ok run "$hc" run --out out --no-progress
    last_line_matches run.out "^frames=[0-9]+ fps=$num p99_ms=$num mpjpe_mm=$num$"
    frames="$(tail -n 1 run.out | sed -E 's/^frames=([0-9]+).*/\1/')"
    [[ "$frames" -gt 0 ]] || fail "no frames"
    [[ "$(wc -l <out/poses.jsonl)" -eq "$frames" ]] || fail "poses.jsonl lines != frames=$frames"
    grep -q '"traceEvents"' out/trace.json || fail "trace.json has no traceEvents"
    grep -q '"fps"' out/summary.json || fail "summary.json has no fps"
    ;;
  studio_run_eval)
    expect_ok studio "$hc" studio --out take --frames 40 --cameras 3 --size 320x240 --masks
    for f in take.json rig.yaml truth.jsonl background/cam0.png cam2/000039.jpg; do
      [[ -e "take/$f" ]] || fail "take lacks $f"
    done
    [[ "$(wc -l <take/truth.jsonl)" -eq 40 ]] || fail "truth.jsonl is not 40 lines"
    expect_ok run "$hc" run --take take --out out --grid 64 --no-progress
    last_line_matches run.out "^frames=40 fps=$num p99_ms=$num mpjpe_mm=$num$"
    expect_ok run2 "$hc" run --take take --out out2 --grid 64 --no-progress --parallel 1
    cmp -s out/poses.jsonl out2/poses.jsonl || fail "replay is not deterministic"
    expect_ok eval "$hc" eval --truth take/truth.jsonl --poses out/poses.jsonl --json eval.json
    last_line_matches eval.out "^mpjpe_mm=$num pck100=$num lost_frames=[0-9]+$"
    grep -q '"mpjpe_mm"' eval.json || fail "eval.json lacks mpjpe_mm"
    ;;
  bad_input)
    expect_error "nonexistent.*not found" "$hc" run --take nonexistent --out out
    expect_error "cameras" "$hc" studio --out t --cameras 2 --frames 2
    expect_error "motion.bvh" "$hc" studio --out t --motion motion.bvh
    printf 'HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition\n' >bad.bvh
    expect_error "bad.bvh:[0-9]+" "$hc" studio --out t --motion bad.bvh
    expect_ok studio "$hc" studio --out take --frames 12 --cameras 3 --size 320x240
    expect_error "rig-yaw.*rig" "$hc" studio --out t --frames 2 --rig take/rig.yaml --rig-yaw 45
    expect_error "rig-yaw" "$hc" studio --out t --frames 2 --rig-yaw 400
    expect_ok run "$hc" run --take take --out out --grid 64 --no-progress
    expect_error "no_such_option" "$hc" run --take take --out out5 --tracker-set no_such_option=1
    expect_error "pelvis_ratio" "$hc" run --take take --out out5 --tracker-set pelvis_ratio=7
    expect_ok logged "$hc" run --take take --out out6 --grid 64 --no-progress --tracker-log \
      --tracker-set elbow_candidates=8
    [[ $(wc -l <out6/tracker.jsonl) -eq 12 ]] || fail "tracker.jsonl has $(wc -l <out6/tracker.jsonl) lines, expected 12"
    grep -q '"frame":11,"state":' out6/tracker.jsonl || fail "tracker.jsonl lacks frame 11"
    head -n 5 out/poses.jsonl >short.jsonl
    expect_error "short.jsonl|truth|frames" "$hc" eval --truth take/truth.jsonl --poses short.jsonl
    echo '{"frame": 0, "joints": oops' >broken.jsonl
    expect_error "broken.jsonl(:1|.*line 1)" "$hc" eval --truth take/truth.jsonl --poses broken.jsonl
    cp -r take take_missing && rm -rf take_missing/cam1
    expect_error "cam1" "$hc" run --take take_missing --out out3 --no-progress
    # a frame of another size in camera 0
    "$hc" studio --out small --frames 1 --cameras 3 --size 320x240 >/dev/null 2>&1 || fail "studio"
    "$hc" studio --out large --frames 1 --cameras 3 --size 640x480 >/dev/null 2>&1 || fail "studio"
    cp -r small take_mixed && cp large/cam0/000000.jpg take_mixed/cam0/000000.jpg
    expect_error "cam0|size|640" "$hc" run --take take_mixed --out out4 --no-progress
    ;;
  *) fail "unknown case" ;;
esac
echo "ok [$case_name]"
