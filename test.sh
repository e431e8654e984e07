#!/usr/bin/env bash
# Runs every check and test of Scarab, installing what they need when it is
# missing (the thumbv7em-none-eabihf, i686-unknown-linux-gnu and
# aarch64-unknown-linux-gnu targets, rustfmt, clippy, llvm-tools,
# qemu-system-arm, qemu-user, 32-bit libgcc and libc, gcc-aarch64-linux-gnu, the Python
# packages of the independent safety, coverage, sortie and companion checks).
#
#   ./test.sh          the quick tier (9 min 53 s on 2 cores in a built
#                      checkout after a change to the host code, about 23 min
#                      on a fresh clone): every check and test, the
#                      independent checks at reduced scale
#   ./test.sh --full   the independent checks at full scale and the firmware's
#                      instruction counts as well: what CI (.ci/run) runs
set -euo pipefail
cd "$(dirname "$0")"
FULL=0
case "${1:-}" in
  "") ;;
  --full) FULL=1 ;;
  *) echo "usage: ./test.sh [--full]" >&2; exit 2 ;;
esac
# step TEXT: names the step that begins, with the seconds since the start (so a
# slow step shows in the log).
step() { printf '== [%4ds] %s\n' "$SECONDS" "$1"; }
# tier QUICK FULL: the first in the quick tier, the second with --full.
tier() { if [ "$FULL" = 1 ]; then echo "$2"; else echo "$1"; fi; }

need_target() {
  if ! rustup target list --installed | grep -qx "$1"; then
    step "installing rust target $1"
    rustup target add "$1"
  fi
}
need_component() {
  if ! rustup component list --installed | grep -q "^$1"; then
    step "installing rustup component $1"
    rustup component add "$1"
  fi
}

need_target thumbv7em-none-eabihf
need_target i686-unknown-linux-gnu
need_target aarch64-unknown-linux-gnu
need_component rustfmt
need_component clippy
need_component llvm-tools
need_deb() {
  if ! command -v "$1" >/dev/null 2>&1; then
    step "installing $2"
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $2
  fi
}
need_deb qemu-aarch64 qemu-user
need_deb aarch64-linux-gnu-gcc "gcc-aarch64-linux-gnu libc6-dev-arm64-cross"
if ! command -v qemu-system-arm >/dev/null 2>&1; then
  step "installing qemu-system-arm"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq qemu-system-arm
fi

if ! echo 'int main(void){return 0;}' | gcc -m32 -x c -o /dev/null - >/dev/null 2>&1; then
  # Not gcc-multilib: Debian does not let it live with the aarch64 cross gcc.
  GCCV=$(gcc -dumpversion 2>/dev/null | cut -d. -f1); GCCV=${GCCV:-12}
  step "installing lib32gcc-$GCCV-dev and libc6-dev-i386 (32-bit linking for the i686 tests)"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "lib32gcc-$GCCV-dev" libc6-dev-i386
fi
# libc6-dev-i386 recommends gcc-multilib, which removes the cross gcc: both
# must still be here (recommends are not installed, and this says so if not).
for t in aarch64-linux-gnu-gcc qemu-aarch64 qemu-system-arm; do
  command -v "$t" >/dev/null 2>&1 || { echo "test.sh: $t is missing after the installs" >&2; exit 1; }
done
echo 'int main(void){return 0;}' | gcc -m32 -x c -o /dev/null - \
  || { echo "test.sh: gcc -m32 cannot link (lib32gcc-dev, libc6-dev-i386)" >&2; exit 1; }
if ! python3 -c "import pymavlink, pyproj, rasterio, numpy, shapely, mavsdk" >/dev/null 2>&1; then
  step "installing the safety, coverage and companion checks' Python packages"
  python3 -m pip install --quiet -r tests/safety/requirements.txt -r tests/coverage/requirements.txt \
    -r tests/companion/requirements.txt
fi

step "cargo fmt --check"
cargo fmt --all -- --check
(cd firmware && cargo fmt -- --check)
step "cargo clippy --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
(cd firmware && cargo clippy --release -- -D warnings)
step "no import circles between source files, nothing in a library importing the binary (scripts/imports.py)"
python3 scripts/imports.py
step "cargo doc --no-deps without warnings"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace --quiet
step "the library builds without the command line's crates (clap, indicatif, serial, sockets, MAVLink)$(tier ' (type-checked)' ' (built)')"
if [ "$FULL" = 1 ]; then
  cargo build -p scarab-host --lib --no-default-features --release
else
  # After clippy the dependencies are checked already: seconds, not minutes.
  cargo check -p scarab-host --lib --no-default-features --quiet
fi
step "scarab-core, scarab-proto and scarab-service build no_std for thumbv7em-none-eabihf"
cargo build -p scarab-core -p scarab-proto -p scarab-service --target thumbv7em-none-eabihf --release
step "the firmware links for QEMU mps2-an386 and fits an STM32F405 (1 MB flash, 128 KB RAM)"
# `scarab firmware build` remaps the checkout's path out of the image (its flash
# size does not grow with the path), as the scripts and tests build it.
cargo build --release -q -p scarab-host
target/release/scarab firmware build --features stm32f405 >/dev/null
target/release/scarab firmware build >/dev/null
step "the QEMU firmware's flash (.vector_table + .text + .rodata + .data) is at most 128 KB (issue 11's budget)"
LLVM_BIN=$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin
"$LLVM_BIN/llvm-size" -A firmware/target/thumbv7em-none-eabihf/release/scarab-firmware | awk '
  $1 ~ /^\.(vector_table|text|rodata|data)$/ {flash += $2}
  END {printf "   flash %d of 131072 bytes\n", flash; exit (flash > 131072)}'
step "tests (host, end-to-end CLI, firmware under QEMU, the aarch64 server under qemu-aarch64)"
# The quick tier leaves out the tests marked #[ignore] for their time (the
# lossy-link test of the firmware under QEMU); the full tier runs them.
cargo test --workspace --release $(tier "" "-- --include-ignored")
step "the core's, the protocol's and the request handling's tests on a 32-bit target (i686), with overflow checks on (profile checked): sizes and offsets from outside in 32-bit arithmetic"
cargo test -p scarab-core -p scarab-proto -p scarab-service --target i686-unknown-linux-gnu --profile checked
SAFETY=$(tier "--scenarios 100 --places 20 --odd 20 --walls 20" "--scenarios 500 --walls 60")
step "independent safety check ($SAFETY; full: 500 random scenarios over four real DEMs, 120 over ten places made from them (across the antimeridian, 70 N, below sea level, ETRS89 UTM, NAD83, the equator, British National Grid, Swiss LV95, Web Mercator, the Dutch RD by an ESRI .prj) , 100 with odd but valid limits and dynamics, and 60 with a zone given a height on a slope (a cone's summit, a real hilltop: a wall from the ground up)); about half also planned and replanned in flight by scarab serve; missions read by pymavlink"
python3 tests/safety/check.py $SAFETY
COMPANION=$(tier 3 6)
step "scarab companion end to end: a vehicle of MAVSDK's vehicle-side plugins, a pymavlink ground station drawing fences (a circle or a polygon across the route mid-flight, an item removed, a zone over the vehicle; a link cut mid-upload and a busy autopilot) on $COMPANION seeded scenarios over real DEMs; the missions the vehicle then holds checked with the safety check's code"
python3 tests/companion/e2e.py --seed 36 --scenarios "$COMPANION"
step "independent DEM reader check: GDAL writes the same heights in 28 encodings (compressions, tiles, integer and float samples, NODATA, pixel-is-point, scale and offset, feet, south-up, rotated, ESRI ASCII with square and GDAL dx/dy cells); each must import to the same grid or be refused by name"
python3 tests/safety/dem_formats.py
COVERAGE=$(tier "--random 6 --geographic 3 --keep-off 4 --keep-off-geographic 2 --variants 3 --hard 3 --projected 2" \
  "--random 40 --geographic 20 --keep-off 24 --keep-off-geographic 12 --variants 30 --hard 24 --projected 12")
step "independent coverage check ($COVERAGE, and the three example fields): random fields over the bundled DEM, over a geographic SRTM tile (resampled to UTM), with no-fly areas across them, on the way or over a side (and no-spray patches), planned with drawn settings (overlap, headland, turn radius and boundary margin, order, objective, angle, speed; turns and links held inside the boundary plus the margin), hard ones (strips narrower than two headlands, low climb limits; patches left out as too steep checked steep on the source DEM) and over heights on the British National Grid (a projection other than UTM, resampled to UTM), missions read by pymavlink, areas by shapely"
python3 tests/coverage/check.py $COVERAGE
SORTIES=$(tier "--random 30" "--random 60")
step "independent sortie check ($SORTIES, and the three example fields): drawn aircraft (tank, rate, pump, masses, battery, hover times), 1-3 refill points and fleets of 1-3; from the exported missions alone: litres within the tank, energy by the documented model within the battery less the reserve, take-off and landing at a refill point, the union of the sorties covering the field, resumes without gap or double spray, the fleet's separation in space and time"
python3 tests/sorties/check.py $SORTIES
if [ "$FULL" = 1 ]; then
  step "instruction counts of one field plan on the firmware (figures, not a timed test)"
  ./scripts/count-instructions.sh
fi
step "all checks passed"
