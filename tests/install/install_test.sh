#!/bin/sh
# The install test (ctest: Install.PrefixRunsAndPackage; tests/install/CMakeLists.txt):
#   install_test.sh CMAKE BUILD_DIR CXX_COMPILER GENERATOR SOURCE_DIR
# 1. cmake --install BUILD_DIR --prefix <tmp>/prefix, and the files a run needs are there;
# 2. the installed seeddem, run from another directory, finds its data in the
#    prefix: data-dir, shapes, timestep on an installed scenario, diagnose
#    --list-candidates (the default parameter file), a 5-seed seed-box run
#    (the default device and its meshes, the default parameters);
# 3. the prefix moved elsewhere still works (nothing absolute compiled in),
#    a data file removed from it is an error that names the prefix (no
#    fall-back to the source tree), SEEDDEM_DATA_DIR overrides the prefix;
# 4. a project outside seeddem builds with find_package(seeddem) against the
#    moved prefix, links seeddem::dem and seeddem::geometry and runs.
set -eu
CMAKE=$1 BUILD=$2 CXX=$3 GEN=$4 SRC=$5

tmp=$(mktemp -d "${TMPDIR:-/tmp}/seeddem-install-test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install test FAILED: $*" >&2; exit 1; }
step() { echo "--- $*"; }
export OMP_WAIT_POLICY=PASSIVE
unset SEEDDEM_DATA_DIR || true

step "install into $tmp/prefix"
"$CMAKE" --install "$BUILD" --prefix "$tmp/prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }
P=$tmp/prefix
D=$P/share/seeddem
for f in bin/seeddem share/seeddem/metering/params/paper.toml share/seeddem/metering/params/table4.toml \
         share/seeddem/metering/scenarios/seed_settle.toml share/seeddem/meshes/seed_meter/device.toml \
         share/seeddem/meshes/seed_meter/plate.stl share/seeddem/meshes/seed_meter/seed_box.stl \
         share/seeddem/meshes/seed_meter/cover.stl share/seeddem/meshes/repose/cylinder.stl \
         include/seeddem/dem/Simulation.hpp include/seeddem/geometry/MeshWall.hpp \
         lib/cmake/seeddem/seeddemConfig.cmake lib/cmake/seeddem/seeddemConfigVersion.cmake; do
  [ -f "$P/$f" ] || fail "$f not installed"
done
if grep -rl "$SRC" "$P/lib/cmake" "$P/share/seeddem" >/dev/null 2>&1; then
  fail "installed package files name the source tree $SRC: $(grep -rl "$SRC" "$P/lib/cmake" "$P/share/seeddem")"
fi

mkdir "$tmp/work"
cd "$tmp/work"

step "seeddem data-dir (from $tmp/work)"
got=$("$P/bin/seeddem" data-dir) || fail "seeddem data-dir"
[ "$got" = "$D" ] || fail "data-dir printed '$got', expected '$D'"

step "seeddem shapes"
"$P/bin/seeddem" shapes > shapes.txt || fail "seeddem shapes"
grep -qi "horse" shapes.txt || fail "seeddem shapes printed no horse-tooth model"

step "seeddem timestep (installed scenario)"
"$P/bin/seeddem" timestep "$D/metering/scenarios/seed_settle.toml" > ts.txt || fail "seeddem timestep"
grep -q "step in use" ts.txt || fail "seeddem timestep printed no step"

step "seeddem diagnose --list-candidates (default parameter file)"
"$P/bin/seeddem" diagnose --list-candidates > cand.txt || fail "diagnose --list-candidates"
[ -s cand.txt ] || fail "diagnose --list-candidates printed nothing"

step "seeddem seedbox --seeds 5 (default device, meshes and parameters)"
"$P/bin/seeddem" seedbox --seeds 5 --seed 1 -t 1 -q --json sb.json > sb.txt || { cat sb.txt; fail "seedbox run"; }
grep -q "\"device_file\": \"$D/meshes/seed_meter/device.toml\"" sb.json || fail "seedbox record: device_file is not the installed one: $(grep device_file sb.json)"
grep -q "\"params_file\": \"$D/metering/params/paper.toml\"" sb.json || fail "seedbox record: params_file is not the installed one"

step "move the prefix: $P -> $tmp/moved"
mv "$P" "$tmp/moved"
P=$tmp/moved
D=$P/share/seeddem
got=$("$P/bin/seeddem" data-dir) || fail "seeddem data-dir after the move"
[ "$got" = "$D" ] || fail "after the move data-dir printed '$got', expected '$D'"
"$P/bin/seeddem" diagnose --list-candidates > cand2.txt || fail "diagnose --list-candidates after the move"
cmp -s cand.txt cand2.txt || fail "diagnose --list-candidates differs after the move"

step "a data file missing from the prefix is an error naming the prefix"
mv "$D/metering/params/paper.toml" "$tmp/paper.toml"
if "$P/bin/seeddem" diagnose --list-candidates > /dev/null 2> err.txt; then
  fail "diagnose --list-candidates succeeded without the prefix's paper.toml (read another copy?)"
fi
grep -q "$D/metering/params/paper.toml: data file not found" err.txt || { cat err.txt; fail "the error does not name the file in the prefix"; }
cat err.txt

step "SEEDDEM_DATA_DIR overrides the prefix"
got=$(SEEDDEM_DATA_DIR="$SRC" "$P/bin/seeddem" data-dir) || fail "data-dir with SEEDDEM_DATA_DIR"
[ "$got" = "$SRC" ] || fail "with SEEDDEM_DATA_DIR data-dir printed '$got'"
SEEDDEM_DATA_DIR="$SRC" "$P/bin/seeddem" diagnose --list-candidates > cand3.txt || fail "diagnose with SEEDDEM_DATA_DIR"
if SEEDDEM_DATA_DIR="$tmp/nowhere" "$P/bin/seeddem" data-dir > /dev/null 2> err2.txt; then
  fail "data-dir succeeded with SEEDDEM_DATA_DIR naming no directory"
fi
grep -q "$tmp/nowhere" err2.txt || { cat err2.txt; fail "the error does not name SEEDDEM_DATA_DIR's folder"; }
mv "$tmp/paper.toml" "$D/metering/params/paper.toml"

step "consumer project: find_package(seeddem) against $P"
"$CMAKE" -S "$SRC/tests/install/consumer" -B "$tmp/consumer" -G "$GEN" -DCMAKE_CXX_COMPILER="$CXX" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$P" > "$tmp/consumer-config.log" 2>&1 \
  || { cat "$tmp/consumer-config.log"; fail "consumer: configure"; }
"$CMAKE" --build "$tmp/consumer" > "$tmp/consumer-build.log" 2>&1 || { cat "$tmp/consumer-build.log"; fail "consumer: build"; }
"$tmp/consumer/consumer" || fail "consumer: run"
echo "install test: OK"
