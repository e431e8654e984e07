#!/usr/bin/env bash
# Exact instruction count of one `field` plan on the firmware (pop 30, 100
# iterations) under QEMU, with the TCG plugin in tools/qemu-insn-count, plus the
# wall time of that plan in QEMU. Prints flash/RAM sizes too.
#   ./scripts/count-instructions.sh            # DBO
#   ALGO=emsdbo ./scripts/count-instructions.sh
set -euo pipefail
ALGO=${ALGO:-dbo}
cd "$(dirname "$0")/.."
cargo build --release -q -p scarab-host
(cd firmware && cargo build --release -q)
ELF=firmware/target/thumbv7em-none-eabihf/release/scarab-firmware
BIN=$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin
PLUGIN=target/libmarkcount.so
gcc -O2 -shared -fPIC -fvisibility=hidden -o $PLUGIN tools/qemu-insn-count/markcount.c
addr() { printf '0x%x' $(( 0x$("$BIN/llvm-nm" -C "$ELF" | grep " scarab_firmware::app::$1::" | cut -d' ' -f1) & ~1 )); }
START=$(addr plan_started); STOP=$(addr plan_finished)
echo "== sizes (llvm-size -B)"; "$BIN/llvm-size" -B "$ELF"
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
LOG=$(mktemp)
qemu-system-arm -M mps2-an386 -cpu cortex-m4 -display none -monitor none \
  -semihosting-config enable=on,target=native \
  -chardev socket,id=u0,host=127.0.0.1,port=$PORT,server=on,wait=off,nodelay=on -serial chardev:u0 \
  -plugin "$PLUGIN,start=$START,stop=$STOP" -d plugin -D "$LOG" -kernel "$ELF" &
QEMU=$!
sleep 1
SCRIPT=$(mktemp)
printf 'upload field\nplan %s 7 3030 30\nstatus\n' "$ALGO" > "$SCRIPT"
T0=$(date +%s.%N)
./target/release/scarab console --tcp 127.0.0.1:$PORT --script "$SCRIPT" | grep -E "^plan|stack_high_water" | sed 's/^/   /'
T1=$(date +%s.%N)
kill -TERM $QEMU; wait $QEMU 2>/dev/null || true
echo "== instructions between plan_started and plan_finished ($ALGO, pop 30, 3030 evaluations)"
grep -E "markcount|window" "$LOG"
echo "== wall time of upload + plan in QEMU: $(python3 -c "print(round($T1-$T0,2))") s"
