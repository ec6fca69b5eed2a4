#!/usr/bin/env bash
# Runs every fuzz target for SECONDS (default 60) each, on nightly, seeded
# from examples/. Uses cargo-fuzz when it is installed, else builds the
# targets with the same coverage instrumentation through plain cargo (no
# sanitizer: the code is safe Rust; what is looked for is a panic, a timeout
# over 10 s or memory over 2 GiB). A finding is left in fuzz/artifacts/TARGET/
# and fails the script; CONTRIBUTING.md says how to turn it into a regression.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
targets=(check_bytes structured lsp_frames map_files launch_signals)

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz: skipped (no nightly toolchain; rustup toolchain install nightly)"
  exit 0
fi

# Seed corpora: the examples as files, and framed didOpen messages of them.
mkdir -p corpus/check_bytes corpus/structured corpus/lsp_frames
for f in ../examples/*.mission ../examples/errors/*.mission; do
  cp "$f" "corpus/check_bytes/$(basename "$f")"
  python3 - "$f" > "corpus/lsp_frames/$(basename "$f").lsp" <<'PY' || true
import json, sys
text = open(sys.argv[1], encoding="utf-8", errors="replace").read()
uri = "file:///fuzz.mission"
msgs = [
    {"jsonrpc": "2.0", "method": "textDocument/didOpen",
     "params": {"textDocument": {"uri": uri, "languageId": "mission", "version": 1, "text": text}}},
    {"jsonrpc": "2.0", "id": 1, "method": "textDocument/hover",
     "params": {"textDocument": {"uri": uri}, "position": {"line": 3, "character": 8}}},
    {"jsonrpc": "2.0", "id": 2, "method": "textDocument/completion",
     "params": {"textDocument": {"uri": uri}, "position": {"line": 5, "character": 2}}},
]
out = sys.stdout.buffer
for m in msgs:
    body = json.dumps(m).encode()
    out.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
PY
done

# Map files: the example map's YAML, image and label image, separated as
# missionc_compiler::fuzzing::map_files splits them; and its regressions.
mkdir -p corpus/map_files
python3 - > corpus/map_files/lab <<'PY'
import sys
parts = [open("../examples/maps/" + f, "rb").read() for f in ("lab.yaml", "lab.pgm", "lab_wet.pgm")]
sys.stdout.buffer.write(b"\n%%\n".join(parts + [b"merge = 2;"]))
PY
cp regressions/map_files/* corpus/map_files/

# launch_signals runs the missionc binary itself (a debug build, as the
# tests leave it); its seeds are its regressions.
export MISSIONC_BIN="$PWD/../target/debug/missionc"
[ -x "$MISSIONC_BIN" ] || (cd .. && cargo build -q --bin missionc)
mkdir -p corpus/launch_signals
cp regressions/launch_signals/* corpus/launch_signals/

flags=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1)
if command -v cargo-fuzz >/dev/null 2>&1; then
  for t in "${targets[@]}"; do
    echo "fuzz: $t for ${seconds}s (cargo fuzz)"
    cargo +nightly fuzz run "$t" "corpus/$t" -- "${flags[@]}"
  done
else
  export RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cdebug-assertions -Coverflow-checks"
  # An explicit target keeps the instrumentation off build scripts and
  # proc macros, as cargo-fuzz does.
  host="$(rustc +nightly -vV | sed -n 's/^host: //p')"
  cargo +nightly build --release --bins --target "$host"
  # Two targets at a time (CI has two cores); launch_signals, which starts
  # agent processes of its own, alone. Each one's output goes to its log,
  # printed when it ends; any finding fails the script.
  run_one() {
    local t="$1"
    mkdir -p "artifacts/$t"
    "target/$host/release/$t" "${flags[@]}" -artifact_prefix="artifacts/$t/" "corpus/$t" \
      > "artifacts/$t.log" 2>&1
  }
  failed=0
  pids=()
  finish() {
    for p in "${pids[@]}"; do
      local t="${p#*:}"
      if ! wait "${p%%:*}"; then
        echo "fuzz: $t found a failure (fuzz/artifacts/$t/)"
        failed=1
      fi
      tail -n 25 "artifacts/$t.log"
    done
    pids=()
  }
  for t in "${targets[@]}"; do
    [ "$t" = launch_signals ] && finish
    echo "fuzz: $t for ${seconds}s"
    run_one "$t" &
    pids+=("$!:$t")
    if [ "$t" = launch_signals ] || [ ${#pids[@]} -ge 2 ]; then finish; fi
  done
  finish
  exit "$failed"
fi
