#!/usr/bin/env bash
# check_package.sh STEP BUILD_DIR PACKAGE_DIR PREFIX: one check of the .deb (see
# CMakeLists.txt). STEP: build (cpack from BUILD_DIR into PACKAGE_DIR), contents
# (dpkg-deb -I / -c: files, conffiles, maintainer scripts, stripped binaries, no
# /usr/local), lintian (no errors), units (systemd-analyze verify on the unpacked tree).
set -euo pipefail
step=$1 build=$2 pkgdir=$3 prefix=$4

if [ "$prefix" != "/usr" ]; then
  echo "skipped: this build tree is configured with CMAKE_INSTALL_PREFIX=$prefix, the" \
       "package needs /usr (scripts/build and scripts/package configure that)"
  exit 77
fi
fail() { echo "FAIL: $*" >&2; exit 1; }

if [ "$step" = build ]; then
  rm -rf "$pkgdir"
  mkdir -p "$pkgdir"
  (cd "$build" && cpack -G DEB -B "$pkgdir") > "$pkgdir/cpack.log" 2>&1 ||
    { cat "$pkgdir/cpack.log"; fail "cpack failed"; }
  rm -rf "$pkgdir/_CPack_Packages"
  ls "$pkgdir"/geoposed_*.deb
  exit 0
fi

deb=$(ls "$pkgdir"/geoposed_*.deb 2>/dev/null | head -1)
[ -n "$deb" ] || fail "no package in $pkgdir (package.build failed?)"

case "$step" in
contents)
  info=$(dpkg-deb -I "$deb")
  echo "$info"
  for field in "Package: geoposed" "Version: " "Architecture: " "Maintainer: " "Depends: .*libc6" \
               "Section: " "Description: "; do
    grep -q "^ $field" <<<"$info" || fail "control has no '$field'"
  done
  # An extended description follows the summary line.
  [ "$(dpkg-deb -f "$deb" Description | wc -l)" -gt 3 ] || fail "no extended description"
  # (lists in variables: grep -q on a pipe would SIGPIPE the writer under pipefail)
  control_files=$(dpkg-deb --ctrl-tarfile "$deb" | tar -t)
  for script in postinst prerm postrm conffiles; do
    grep -qx "./$script" <<<"$control_files" || fail "no $script"
  done
  ctrl=$(mktemp -d)
  trap 'rm -rf "$ctrl"' EXIT
  dpkg-deb -e "$deb" "$ctrl"
  [ "$(cat "$ctrl/conffiles")" = "/etc/geoposed/geoposed.yaml" ] || fail "conffiles: $(cat "$ctrl/conffiles")"
  for s in postinst prerm postrm; do sh -n "$ctrl/$s" || fail "$s: syntax"; done
  grep -q "deb-systemd-helper enable" "$ctrl/postinst" || fail "postinst does not enable the units"
  grep -q "systemd-sysusers.* geoposed.conf" "$ctrl/postinst" || fail "postinst: no sysusers"
  grep -q "udevadm trigger --action=change --subsystem-match=iio" "$ctrl/postinst" ||
    fail "postinst does not apply the udev rule to the IIO devices"
  grep -q "daemon-reload" "$ctrl/postinst" || fail "postinst: no daemon-reload"
  grep -q "deb-systemd-invoke stop geoposed.service geoposed.socket" "$ctrl/prerm" ||
    fail "prerm does not stop the units"
  grep -q "deb-systemd-helper purge" "$ctrl/postrm" || fail "postrm does not purge the units"

  files=$(dpkg-deb -c "$deb" | awk '{print $6}')
  for f in ./usr/bin/geoposed ./usr/bin/geoposectl ./etc/geoposed/geoposed.yaml \
           ./usr/lib/systemd/system/geoposed.service ./usr/lib/systemd/system/geoposed.socket \
           ./usr/lib/sysusers.d/geoposed.conf ./usr/lib/udev/rules.d/60-geoposed-iio.rules \
           ./usr/share/doc/geoposed/copyright ./usr/share/doc/geoposed/changelog.Debian.gz \
           ./usr/share/doc/geoposed/service.md \
           ./usr/share/man/man1/geoposed.1.gz ./usr/share/man/man1/geoposectl.1.gz \
           ./usr/share/man/man1/geoposed-replay.1.gz ./usr/share/man/man1/geoposed-run.1.gz \
           ./usr/share/man/man1/geoposed-record.1.gz; do
    grep -qx "$f" <<<"$files" || fail "$f is not in the package"
  done
  if grep -q "^./usr/local" <<<"$files"; then fail "files under /usr/local"; fi

  root=$(mktemp -d)
  trap 'rm -rf "$ctrl" "$root"' EXIT
  dpkg-deb -x "$deb" "$root"
  for b in geoposed geoposectl; do
    sections=$(readelf -S "$root/usr/bin/$b")
    if grep -q '\.debug_' <<<"$sections"; then fail "$b is not stripped"; fi
    "$root/usr/bin/$b" --version >/dev/null || fail "$b --version fails"
  done
  # The copyright file is machine-readable (DEP-5).
  head -1 "$root/usr/share/doc/geoposed/copyright" |
    grep -qx "Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/" ||
    fail "copyright is not in the machine-readable format"
  changelog=$(zcat "$root/usr/share/doc/geoposed/changelog.Debian.gz")
  head -1 <<<"$changelog" | grep -q "^geoposed ($(dpkg-deb -f "$deb" Version)) " || fail "changelog: wrong version"
  man_replay=$(zcat "$root/usr/share/man/man1/geoposed-replay.1.gz")
  grep -q -- 'no\\-slam' <<<"$man_replay" ||
    fail "geoposed-replay(1) does not list --no-slam"
  echo "contents ok: $(wc -l <<<"$files") entries"
  ;;
lintian)
  # Errors fail; warnings and info are printed.
  lintian --fail-on error --tag-display-limit 0 "$deb"
  echo "lintian: no errors"
  ;;
units)
  root=$(mktemp -d)
  trap 'rm -rf "$root"' EXIT
  dpkg-deb -x "$deb" "$root"
  units=$root/usr/lib/systemd/system
  # ExecStart's program is the one the package installs.
  exec_start=$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$units/geoposed.service")
  [ "$exec_start" = /usr/bin/geoposed ] || fail "ExecStart=$exec_start"
  [ -x "$root$exec_start" ] || fail "ExecStart=$exec_start is not in the package"
  # Every Documentation=file: page is shipped.
  for u in geoposed.service geoposed.socket; do
    for doc in $(sed -n 's/^Documentation=//p' "$units/$u"); do
      case "$doc" in
        file:*) [ -f "$root${doc#file:}" ] || fail "$u: Documentation=$doc is not shipped" ;;
        man:*) page=${doc#man:}; n=${page%%(*}; sec=${page#*(}; sec=${sec%)}
               [ -f "$root/usr/share/man/man$sec/$n.$sec.gz" ] ||
                 fail "$u: Documentation=$doc is not shipped" ;;
      esac
    done
  done
  # verify on the packaged units; ExecStart points into the unpacked tree because the
  # package is not installed here (the rest of the unit is checked as shipped).
  check=$root/verify
  mkdir -p "$check"
  sed "s|^ExecStart=/usr/bin/geoposed|ExecStart=$root/usr/bin/geoposed|" \
    "$units/geoposed.service" > "$check/geoposed.service"
  cp "$units/geoposed.socket" "$check/"
  out=$(systemd-analyze verify "$check/geoposed.service" "$check/geoposed.socket" 2>&1) ||
    { echo "$out"; fail "systemd-analyze verify"; }
  [ -z "$out" ] || { echo "$out"; fail "systemd-analyze verify printed warnings"; }
  echo "units ok"
  ;;
*) fail "unknown step $step" ;;
esac
