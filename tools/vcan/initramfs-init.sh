#!/bin/busybox sh
# /init of the QEMU guest's initramfs, built by tools/vcan.sh: loads the virtio and 9p modules
# listed in /modules, mounts the host's root over virtio-9p (and its /usr again, read-only and
# cached, which makes program start faster) and hands over to guest-init.sh there as PID 1.
/bin/busybox mkdir -p /dev /root
/bin/busybox mount -t devtmpfs devtmpfs /dev
exec >/dev/console 2>&1
fail() {
  echo "vcan-initramfs: FAILED: $*"
  /bin/busybox poweroff -f
}
for m in $(/bin/busybox cat /modules); do
  /bin/busybox insmod "$m" || fail "insmod $m"
done
share="trans=virtio,version=9p2000.L,msize=262144"
/bin/busybox mount -t 9p -o "$share,cache=mmap" root /root || fail "mounting the host's root"
/bin/busybox mount -t 9p -o "$share,cache=loose,ro" usr /root/usr || fail "mounting the host's /usr"
exec /bin/busybox chroot /root /bin/bash "$vcan_dir/init"
