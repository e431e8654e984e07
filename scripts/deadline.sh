#!/usr/bin/env bash
# The deadline behaviour on the firmware under QEMU: one `field` plan with a
# 1 s deadline and an evaluation budget it cannot spend in time (1,000,000),
# with deadline-aware schedules (T fitted to the measured rate) and with the
# fixed schedule of the budget (the plan is then stopped early in its
# exploration). QEMU's speed is not a Cortex-M4's: the figures show the
# behaviour, not board timings.
#   ./scripts/deadline.sh            # seeds 1-5, DBO and EMSDBO
set -euo pipefail
SEEDS=${SEEDS:-"1 2 3 4 5"}
DEADLINE=${DEADLINE:-1000}
cd "$(dirname "$0")/.."
cargo build --release -q -p scarab-host
ELF=$(target/release/scarab firmware build)
echo "| algorithm | seed | deadline-aware: cost (iterations, evaluations) | fixed schedule: cost (iterations of planned) |"
echo "|---|---|---|---|"
for ALGO in dbo emsdbo; do
  for SEED in $SEEDS; do
    PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
    qemu-system-arm -M mps2-an386 -cpu cortex-m4 -display none -monitor none \
      -semihosting-config enable=on,target=native \
      -chardev socket,id=u0,host=127.0.0.1,port=$PORT,server=on,wait=off,nodelay=on -serial chardev:u0 \
      -kernel "$ELF" &
    QEMU=$!
    for _ in $(seq 50); do (exec 3<>/dev/tcp/127.0.0.1/$PORT) 2>/dev/null && break; sleep 0.1; done
    SCRIPT=$(mktemp)
    printf 'upload field\nplan %s %s 1000000 30 %s\nstatus\nplan %s %s 1000000 30 %s - fixed\nstatus\n' \
      "$ALGO" "$SEED" "$DEADLINE" "$ALGO" "$SEED" "$DEADLINE" > "$SCRIPT"
    OUT=$(./target/release/scarab console --tcp 127.0.0.1:$PORT --script "$SCRIPT")
    kill -TERM $QEMU; wait $QEMU 2>/dev/null || true
    rm -f "$SCRIPT"
    fmt() { sed -E 's/^plan \(([A-Za-z]+)\): ([A-Z]+) cost ([0-9.]+), violation ([0-9.]+).* ([0-9]+) evaluations, ([0-9]+) iterations/\2 \3 (V \4), \6 it, \5 ev, \1/'; }
    A=$(echo "$OUT" | grep -E "^plan" | sed -n 1p | fmt)
    F=$(echo "$OUT" | grep -E "^plan" | sed -n 2p | fmt)
    PA=$(echo "$OUT" | grep -oE "planned: [0-9]+" | sed -n 1p | cut -d' ' -f2)
    PF=$(echo "$OUT" | grep -oE "planned: [0-9]+" | sed -n 2p | cut -d' ' -f2)
    echo "| $ALGO | $SEED | $A (planned $PA) | $F (planned $PF) |"
  done
done
