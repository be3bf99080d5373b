#!/usr/bin/env bash
# The installed tree on its own (issue 26): `cmake --install BUILD --prefix P`
# into a fresh folder, static checks of what was installed (every program,
# the page, the docs, the examples, the service and the batch scripts; no
# file refers to the build or source tree; no RPATH outside the system), then,
# in a mount namespace where the source and build trees are hidden under empty
# tmpfs mounts, from P alone: render an example, serve a sample set with
# `farm-client view --no-open` and load it in headless chromium, run
# farm-scheduler and submit the demo tour.
#
#   install_test.sh BUILD_DIR SOURCE_DIR [--installed PREFIX]
# --installed skips the install and checks PREFIX (the Debian package's /usr:
# deploy/package-test.sh); the trees are hidden all the same.
set -euo pipefail
build=$(realpath "$1")
source=$(realpath "$2")
prefix=""
[ "${3:-}" = --installed ] && prefix=$4

work=$(mktemp -d /tmp/volfarm-install-test.XXXXXX)
cleanup() { [ -n "${VOLFARM_KEEP_TEST_FARM:-}" ] || rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "install_test: FAIL: $*" >&2; exit 1; }

if [ -z "$prefix" ]; then
  prefix=$work/prefix
  cmake --install "$build" --prefix "$prefix" >"$work/install.log" 2>&1 || { cat "$work/install.log"; fail "cmake --install"; }
fi
echo "install_test: checking $prefix"

# What must be there.
programs=(farm-render farm-scheduler farm-client farm-convert farm-recolor farm-assemble)
for p in "${programs[@]}"; do [ -x "$prefix/bin/$p" ] || fail "no $prefix/bin/$p"; done
doc=$prefix/share/doc/volfarm
for f in share/volfarm/explorer/index.html share/volfarm/explorer/js/main.js \
         share/volfarm/slurm/render.sbatch share/volfarm/slurm/render-array.sbatch \
         share/doc/volfarm/README.md share/doc/volfarm/docs/job-format.md share/doc/volfarm/docs/job.xsd \
         share/doc/volfarm/docs/scheduler.md share/doc/volfarm/examples/taylor-green-tour.xml \
         share/doc/volfarm/examples/scheduler.toml lib/systemd/system/farm-scheduler.service; do
  [ -s "$prefix/$f" ] || fail "no $prefix/$f"
done
[ -x "$prefix/share/volfarm/slurm/render.sbatch" ] || fail "render.sbatch is not executable"
for p in "${programs[@]}"; do  # a man page each, from the program's --help, with its options
  page=$prefix/share/man/man1/$p.1.gz
  zcat "$page" 2>/dev/null | grep -q '^\.SH NAME' || fail "no man page $page"
  zcat "$page" | grep -q '^\\fB\\-\\-version\\fR' || fail "$page lists no --version option"
done
grep -q "^ExecStart=$prefix/bin/farm-scheduler " "$prefix/lib/systemd/system/farm-scheduler.service" \
  || fail "the service does not start $prefix/bin/farm-scheduler"

# Nothing refers to the trees it was built from (binaries and the compressed
# man pages included), and the programs load their libraries from the system only.
ours=("${programs[@]/#/$prefix/bin/}" "$prefix/share/volfarm" "$doc" "$prefix/lib/systemd/system/farm-scheduler.service")
if grep -rlF -e "$source" -e "$build" "${ours[@]}" >"$work/refs" 2>/dev/null \
   || zgrep -lF -e "$source" -e "$build" "$prefix"/share/man/man1/farm-*.1.gz >>"$work/refs" 2>/dev/null; then
  fail "installed files name the source or build tree: $(tr '\n' ' ' <"$work/refs")"
fi
for p in "${programs[@]}"; do
  paths=$(readelf -d "$prefix/bin/$p" | sed -n 's/.*(R\(UN\)\{0,1\}PATH).*\[\(.*\)\]/\2/p' | tr ':' ' ')
  for dir in $paths; do
    case "$dir" in /usr/lib/*|/lib/*) ;; *) fail "$p has RPATH/RUNPATH $dir" ;; esac
  done
done
xmllint --noout "$doc/docs/job.xsd" || fail "job.xsd is not well-formed"
xmllint --noout --schema "$doc/docs/job.xsd" "$doc/examples/taylor-green-tour.xml" 2>"$work/xsd.log" \
  || { cat "$work/xsd.log"; fail "the installed tour does not validate against the installed job.xsd"; }

# The rest runs with the trees hidden: only $prefix and $work are left.
cp "$(dirname "$0")/installed_run.sh" "$work/installed_run.sh"
hide=("$source")
case "$build/" in "$source"/*) ;; *) hide+=("$build") ;; esac
if [ "$(id -u)" -eq 0 ]; then ns=(unshare --mount); else ns=(unshare --user --map-root-user --mount); fi
cd "$work"
"${ns[@]}" bash -c '
  set -e
  for d in "${@:3}"; do mount -t tmpfs -o size=1m,ro volfarm-hidden "$d"; done
  exec bash "$1" "$2"' hide "$work/installed_run.sh" "$prefix" "${hide[@]}" \
  || fail "the installed tools (log above)"
echo "install_test: PASS"
