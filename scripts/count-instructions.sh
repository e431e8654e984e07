#!/usr/bin/env bash
# Exact instruction counts of one `field` plan on the firmware (pop 30, 100
# iterations) under QEMU, for DBO and EMSDBO, with the TCG plugins in
# tools/: markcount (the exact count between plan_started and plan_finished)
# and profile (the same window by translation block, mapped to functions with
# llvm-nm). Prints flash, static RAM, the stack high-water mark, the plan, and
# the top functions per evaluation. Needs the llvm-tools component, gcc and
# qemu-system-arm (./test.sh and .ci/run install them).
#   ./scripts/count-instructions.sh               # DBO and EMSDBO
#   ALGOS=emsdbo TOP=40 ./scripts/count-instructions.sh
#   EVALS=3030 ITERS=- ./scripts/count-instructions.sh   # a budget, no iteration cap
set -euo pipefail
ALGOS=${ALGOS:-"dbo emsdbo"}
TOP=${TOP:-25}
SEED=${SEED:-7}
EVALS=${EVALS:-1000000}
ITERS=${ITERS:-100}
cd "$(dirname "$0")/.."
cargo build --release -q -p scarab-host
ELF=$(target/release/scarab firmware build)
BIN=$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin
[ -x "$BIN/llvm-nm" ] || { echo "llvm-nm missing: rustup component add llvm-tools" >&2; exit 1; }
mkdir -p target
gcc -O2 -shared -fPIC -fvisibility=hidden -o target/libmarkcount.so tools/qemu-insn-count/markcount.c
gcc -O2 -shared -fPIC -fvisibility=hidden -o target/libprofile.so tools/qemu-insn-profile/profile.c
addr() { printf '0x%x' $(( 0x$("$BIN/llvm-nm" -C "$ELF" | grep " scarab_firmware::board::$1::" | cut -d' ' -f1) & ~1 )); }
START=$(addr plan_started); STOP=$(addr plan_finished)
echo "== sizes (llvm-size -A: flash = .vector_table + .text + .rodata + .data, static RAM = .data + .bss + .uninit)"
"$BIN/llvm-size" -A "$ELF" | awk '
  $1 ~ /^\.(vector_table|text|rodata)$/ {flash += $2}
  $1 == ".data" {flash += $2; ram += $2}
  $1 ~ /^\.(bss|uninit)$/ {ram += $2}
  END {printf "   flash %d bytes (%.1f KB), static RAM %d bytes (%.1f KB)\n", flash, flash/1024, ram, ram/1024}'
"$BIN/llvm-nm" -C -n "$ELF" > target/firmware.syms
for ALGO in $ALGOS; do
  PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
  LOG=$(mktemp); PROF=$(mktemp)
  qemu-system-arm -M mps2-an386 -cpu cortex-m4 -display none -monitor none \
    -semihosting-config enable=on,target=native \
    -chardev socket,id=u0,host=127.0.0.1,port=$PORT,server=on,wait=off,nodelay=on -serial chardev:u0 \
    -plugin "target/libmarkcount.so,start=$START,stop=$STOP" \
    -plugin "target/libprofile.so,start=$START,stop=$STOP,out=$PROF" \
    -d plugin -D "$LOG" -kernel "$ELF" &
  QEMU=$!
  for _ in $(seq 50); do (exec 3<>/dev/tcp/127.0.0.1/$PORT) 2>/dev/null && break; sleep 0.1; done
  SCRIPT=$(mktemp)
  printf 'upload field\nplan %s %s %s 30 - %s\nstatus\n' "$ALGO" "$SEED" "$EVALS" "$ITERS" > "$SCRIPT"
  echo "== $ALGO: one field plan, pop 30, $ITERS iterations at most, $EVALS evaluations at most, seed $SEED"
  OUT=$(./target/release/scarab console --tcp 127.0.0.1:$PORT --script "$SCRIPT")
  kill -TERM $QEMU; wait $QEMU 2>/dev/null || true
  echo "$OUT" | grep -E "^plan" | sed 's/^/   /'
  SPENT=$(echo "$OUT" | grep -E "^plan" | sed -E 's/.* ([0-9]+) evaluations.*/\1/')
  echo "   stack high-water mark: $(echo "$OUT" | grep -oE 'stack_high_water: [0-9]+' | tail -1 | cut -d' ' -f2) bytes"
  INSNS=$(grep -oE 'window\[0\]=[0-9]+' "$LOG" | cut -d= -f2)
  python3 - "$PROF" target/firmware.syms "$INSNS" "$SPENT" "$TOP" <<'PY'
import bisect, re, sys
prof, syms, insns, evals, top = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
addrs, names = [], []
for line in open(syms):
    parts = line.split(' ', 2)
    if len(parts) == 3 and parts[1] in 'tTwW':
        name = re.sub(r'::h[0-9a-f]{16}$', '', parts[2].strip())
        addrs.append(int(parts[0], 16) & ~1); names.append(name)
by = {}
for line in open(prof):
    pc, n = line.split()
    i = bisect.bisect_right(addrs, int(pc, 16)) - 1
    name = names[i] if i >= 0 else '?'
    by[name] = by.get(name, 0) + int(n)
print(f"   instructions in the plan: {insns:,} ({insns / evals:,.0f} per evaluation, {evals} evaluations)")
print(f"   | function | instructions per evaluation | share |")
print(f"   |---|---|---|")
tot = sum(by.values())
for name, n in sorted(by.items(), key=lambda kv: -kv[1])[:top]:
    print(f"   | `{name[:90]}` | {n / evals:,.0f} | {100 * n / tot:.1f} % |")
PY
  cp "$PROF" "target/profile-$ALGO.txt"; rm -f "$LOG" "$PROF" "$SCRIPT"
done
