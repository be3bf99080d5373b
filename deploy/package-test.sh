#!/usr/bin/env bash
# The Debian package as a user gets it: `cpack -G DEB` in the build, then
# `apt-get install ./volfarm_*.deb` on this machine, the installed tools run
# from /usr alone (tests/install/install_test.sh --installed /usr: an example
# rendered, a sample set in headless chromium, the demo tour through
# farm-scheduler, with the source and build trees hidden), the man pages read,
# and `apt-get purge`, after which nothing of the package is left: every path
# `dpkg -L volfarm` listed is gone unless it was there before, no file named
# for volfarm or its programs is left under /usr, /etc, /var or /opt, and the
# packages installed for it are purged too.
#
# It installs system-wide, so it runs after ctest (deploy/test.sh), as root,
# one at a time on this machine (a lock), refuses to touch a volfarm that was
# installed before, and purges in every case on its way out.
#   bash deploy/package-test.sh [BUILD_DIR]        (default build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
source=$PWD
build=$(realpath "${1:-build/release}")
[ "$(id -u)" -eq 0 ] || { echo "package-test: needs root (apt-get install)" >&2; exit 2; }

exec 9>/var/lock/volfarm-package-test.lock
flock -w 1800 9 || { echo "package-test: another package test holds the lock for 30 min" >&2; exit 1; }
if dpkg-query -W -f='${Status}' volfarm 2>/dev/null | grep -q installed; then
  echo "package-test: volfarm is already installed on this machine; not replacing it" >&2
  exit 1
fi

work=$(mktemp -d /tmp/volfarm-package-test.XXXXXX)
apt=(apt-get -y -qq -o DPkg::Lock::Timeout=600)
export DEBIAN_FRONTEND=noninteractive
# Files named for volfarm or its programs, outside the trees and /tmp.
leftovers() {
  find /usr /etc /var /opt -xdev \( -iname '*volfarm*' -o -name 'farm-render*' -o -name 'farm-scheduler*' \
       -o -name 'farm-client*' -o -name 'farm-convert*' -o -name 'farm-recolor*' -o -name 'farm-assemble*' \) \
       -not -path '/var/lock/volfarm-package-test.lock' -print 2>/dev/null | sort
}

installed=0
finish() {
  rc=$?
  if [ "$installed" = 1 ]; then
    "${apt[@]}" purge volfarm >/dev/null 2>&1 || dpkg --purge volfarm >/dev/null 2>&1 || true
    new=$(comm -13 "$work/packages.before" <(dpkg-query -W -f='${Package}\n' | sort) || true)
    [ -z "$new" ] || "${apt[@]}" purge $new >/dev/null 2>&1 || true
  fi
  [ -n "${VOLFARM_KEEP_TEST_FARM:-}" ] || rm -rf "$work"
  exit $rc
}
trap finish EXIT
fail() { echo "package-test: FAIL: $*" >&2; exit 1; }

(cd "$build" && rm -f volfarm_*.deb && cpack -G DEB >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack -G DEB"; }
deb=$(ls "$build"/volfarm_*_amd64.deb)
echo "package-test: built $(basename "$deb") ($(du -h "$deb" | cut -f1))"

# The package's paths, and which of them (/usr, /usr/bin, ...) exist before it.
dpkg-deb -c "$deb" | awk '{print $6}' | sed -e 's#^\./#/#' -e 's#/$##' | grep . | sort >"$work/paths"
existing() { while read -r f; do if [ -e "$f" ]; then echo "$f"; fi; done <"$work/paths"; }
existing >"$work/existing.before"
dpkg-query -W -f='${Package}\n' | sort >"$work/packages.before"
leftovers >"$work/leftovers.before"
installed=1
# --no-remove: installing it must not remove any package of this machine.
"${apt[@]}" --no-remove install "$deb" >"$work/apt.log" 2>&1 || { cat "$work/apt.log"; fail "apt-get install $deb"; }
dpkg -L volfarm >"$work/files"
for p in farm-render farm-scheduler farm-client farm-convert farm-recolor farm-assemble; do
  [ "$(command -v $p)" = "/usr/bin/$p" ] || fail "$p is not /usr/bin/$p on the PATH"
done
ls /etc/systemd/system/*.wants/farm-scheduler.service >/dev/null 2>&1 && fail "the package enabled farm-scheduler.service"
[ -f /usr/lib/systemd/system/farm-scheduler.service ] || fail "no /usr/lib/systemd/system/farm-scheduler.service"
if command -v man >/dev/null; then  # man finds and renders each page (-l: no cat page cached in /var/cache/man)
  for p in farm-render farm-scheduler farm-client farm-convert farm-recolor farm-assemble; do
    page=$(man -w "$p" 2>&1)
    [ "$page" = "/usr/share/man/man1/$p.1.gz" ] || fail "man -w $p: $page"
    MANWIDTH=80 man -l "$page" 2>/dev/null | grep -q -- '--version' || fail "man $p shows no --version"
  done
fi
echo "package-test: installed $(wc -l <"$work/files") paths, $(/usr/bin/farm-render --version)"

bash tests/install/install_test.sh "$build" "$source" --installed /usr || fail "the installed tools"

"${apt[@]}" purge volfarm >"$work/purge.log" 2>&1 || { cat "$work/purge.log"; fail "apt-get purge volfarm"; }
installed=0
new=$(comm -13 "$work/packages.before" <(dpkg-query -W -f='${Package}\n' | sort) || true)
[ -z "$new" ] || { "${apt[@]}" purge $new >/dev/null; echo "package-test: purged what it pulled in: $new"; }
dpkg-query -W -f='${Status}' volfarm 2>/dev/null | grep -q "ok installed\|config-files" && fail "volfarm is still known to dpkg"
left=$(comm -13 "$work/existing.before" <(existing))
[ -z "$left" ] || fail "left behind by the purge: $left"
leftovers >"$work/leftovers.after"
extra=$(comm -13 "$work/leftovers.before" "$work/leftovers.after")
[ -z "$extra" ] || fail "files named for volfarm left behind: $extra"
echo "package-test: PASS (installed, ran, purged; nothing left behind)"
