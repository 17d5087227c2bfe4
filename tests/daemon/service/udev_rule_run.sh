#!/bin/sh
# udev_rule_run.sh UDEVADM SYS GROUP_FILE SYSPATH ACTION RULES...
#
# Runs `udevadm test --action=ACTION SYSPATH` with udev's own rule engine on a fake sysfs
# tree, with only RULES loaded. Must run in a private mount namespace (the test starts
# it under `unshare --mount`, or `unshare --map-root-user --mount` when not root); the
# mounts below are undone when the namespace goes:
#   /sys        <- SYS (the fake tree: its writes persist in SYS for the test to read)
#   /etc/group  <- GROUP_FILE (the system's groups plus geoposed.sysusers' ones)
#   /run, /dev  <- empty tmpfs (udev's database and device nodes stay in here);
#                  /dev/iio:deviceN is made as a character device where mknod may
#   every udev rules directory <- empty; RULES copied to /run/udev/rules.d
# Prints udevadm's output, then "node GROUP MODE" of the device node if there is one.
set -eu
udevadm=$1 sys=$2 group=$3 syspath=$4 action=$5
shift 5

for d in /etc/udev/rules.d /usr/local/lib/udev/rules.d /usr/lib/udev/rules.d /lib/udev/rules.d; do
  if [ -d "$d" ]; then mount -t tmpfs tmpfs "$d"; fi
done
mount -t tmpfs tmpfs /run
mkdir -p /run/udev/rules.d
for r in "$@"; do cp "$r" /run/udev/rules.d/; done
mount --bind "$group" /etc/group
mount --bind "$sys" /sys
mount -t tmpfs tmpfs /dev

devname=$(sed -n 's/^DEVNAME=//p' "$syspath/uevent")
majmin=$(cat "$syspath/dev")
mknod "/dev/$devname" c "${majmin%%:*}" "${majmin##*:}" 2>/dev/null || true

SYSTEMD_DEVICE_VERIFY_SYSFS=0 "$udevadm" test --action="$action" "$syspath" 2>&1
if [ -c "/dev/$devname" ]; then
  echo "node $(stat -c '%G %a' "/dev/$devname")"
fi
