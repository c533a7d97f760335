"""The guest's initramfs: a static busybox, a few kernel modules and /init.

The archive is written here in the kernel's "newc" cpio format, so building
it needs neither root (device nodes are just header fields) nor a cpio tool.
/init is a busybox shell script (INIT_SCRIPT below). It reads what to run
from the run share that the host fills for each start, so one cached
initramfs serves every command.
"""

import os
import stat

# Kernel modules the guest needs, as top-level names. Their dependencies
# and load order come from depmod's modules.dep (see vcan_guest).
GUEST_MODULES = [
    "virtio_pci",  # the PCI transport for every virtio device below
    "virtio_console",  # virtio-serial ports: the command's stdout/stderr and signals
    "virtio_rng",  # entropy, so getrandom() never waits
    "9pnet_virtio",  # 9p over virtio: the host root and the writable folders
    "9p",
    "can_raw",  # SocketCAN: raw sockets, broadcast manager, gateway
    "can_bcm",
    "can_gw",
    "vcan",
    "vxcan",
    "slcan",  # serial-line CAN: an emulated MCU's USART as a CAN interface (owmr.pil)
]

# Virtio-serial port numbers; the guest sees them as /dev/vport0pN.
PORT_STDOUT = 1
PORT_STDERR = 2
PORT_CONTROL = 3

# The 9p mount tags.
TAG_ROOT = "owmr.root"
TAG_RUN = "owmr.run"
TAG_WRITABLE = "owmr.rw{}"

# /init. Reads from the run share (mounted at /owmr-run, and at
# /run/owmr inside the command's root):
#   channels  interface names, one a line
#   writable  "TAG PATH" lines, mounted read-write at PATH in that order
#   cmd.sh    the command as a shell script (environment, cd, exec)
#   tmpfs     optional: the folders to cover with tmpfs (default /tmp /var/tmp /run)
#   rwcache   optional: the 9p cache mode of the writable folders (default loose)
#   cached    optional: folders inside writable ones to keep read-only and cached
# and writes there:
#   pid       the command's pid, which is also its process group and session
#   status    the command's exit status (128+n after signal n)
#   error     why the guest stopped before the command could run
# On the control port it says "started" once the command runs, and it reads
# signal names to send to the command's process group.
# The kernel console, where this script's own messages go, is a log file on
# the host; the command's stdout and stderr are virtio ports of their own.
INIT_SCRIPT = r"""#!/bin/sh
PATH=/bin
export PATH
R=/newroot
die() {
    echo "owmr-init: $*" >/dev/console
    echo "$*" >/owmr-run/error 2>/dev/null
    sync
    poweroff -f
}
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
# The writable folders are cached in the guest; write back within a second,
# so little is lost even if the guest is killed.
echo 100 >/proc/sys/vm/dirty_expire_centisecs
echo 100 >/proc/sys/vm/dirty_writeback_centisecs
while read -r m; do
    insmod "/lib/owmr/$m" || die "insmod $m failed"
done </lib/owmr/modules
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000,cache=mmap owmr.run /owmr-run || die "cannot mount the run share"
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000,cache=loose,ro owmr.root $R || die "cannot mount the host root"
mount -t proc proc $R/proc || die "cannot mount /proc"
mount -t sysfs sys $R/sys || die "cannot mount /sys"
mount -t devtmpfs dev $R/dev || die "cannot mount /dev"
mkdir -p $R/dev/pts $R/dev/shm
mount -t devpts -o gid=5,mode=620,ptmxmode=666 devpts $R/dev/pts
mount -t tmpfs -o mode=1777 shm $R/dev/shm
ln -sf /proc/self/fd $R/dev/fd
ln -sf /proc/self/fd/0 $R/dev/stdin
ln -sf /proc/self/fd/1 $R/dev/stdout
ln -sf /proc/self/fd/2 $R/dev/stderr
# A bus session keeps the host's /tmp (a writable folder) and names the rest.
tmpfs="/tmp /var/tmp /run"
[ -s /owmr-run/tmpfs ] && tmpfs=$(cat /owmr-run/tmpfs)
for d in $tmpfs; do
    mount -t tmpfs -o mode=1777 tmp $R$d || die "cannot mount tmpfs on $d"
done
chmod 755 $R/run
mkdir -p $R/run/owmr $R/run/lock
mount --bind /owmr-run $R/run/owmr || die "cannot bind the run share"
# A session lives while the host edits its files: it caches nothing (mmap).
# The folders in "cached" (a session's virtualenv) stay the cached read-only
# root's, bound back over the writable folder that holds them.
rwcache=loose
[ -s /owmr-run/rwcache ] && rwcache=$(cat /owmr-run/rwcache)
n=0
[ -s /owmr-run/cached ] && while read -r dir; do
    mkdir -p /owmr-ro/$n && mount --bind "$R$dir" /owmr-ro/$n && n=$((n + 1))
done </owmr-run/cached
while read -r tag dir; do
    mkdir -p "$R$dir" 2>/dev/null
    mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000,cache=$rwcache "$tag" "$R$dir" || die "cannot mount $dir read-write"
done </owmr-run/writable
n=0
[ -s /owmr-run/cached ] && while read -r dir; do
    mount --bind /owmr-ro/$n "$R$dir" && n=$((n + 1))
done </owmr-run/cached
hostname owmr-vcan
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo || die "cannot route multicast on lo"
while read -r ch; do
    ip link add dev "$ch" type vcan || die "cannot create $ch"
    ip link set "$ch" up || die "cannot bring $ch up"
done </owmr-run/channels
n=0
while [ ! -e /dev/vport0p3 ] && [ $n -lt 500 ]; do
    sleep 0.01
    n=$((n + 1))
done
[ -e /dev/vport0p3 ] || die "no virtio-serial ports"
exec 3<>/dev/vport0p3
(while read -r sig; do
    [ -s /owmr-run/pid ] && kill -s "$sig" "-$(cat /owmr-run/pid)" 2>/dev/null
done) <&3 &
echo started >&3
# In the foreground, so the command starts with default signal handlers
# (a shell's background job would start with SIGINT ignored).
env -i setsid chroot $R /bin/sh /run/owmr/cmd.sh </dev/null >/dev/vport0p1 2>/dev/vport0p2 3>&-
echo $? >/owmr-run/status
sync
poweroff -f
"""


class CpioWriter:
    """Writes a newc cpio archive, the format the kernel unpacks as its initramfs."""

    def __init__(self, f):
        self._f = f
        self._ino = 1

    def _entry(self, name, mode, data=b"", rdev=(0, 0)):
        name_b = name.encode() + b"\0"
        fields = [
            self._ino, mode, 0, 0, 1, 0, len(data), 0, 0, rdev[0], rdev[1], len(name_b), 0,
        ]
        self._ino += 1
        header = b"070701" + b"".join(b"%08x" % v for v in fields)
        self._f.write(header + name_b)
        self._f.write(b"\0" * (-(len(header) + len(name_b)) % 4))
        self._f.write(data)
        self._f.write(b"\0" * (-len(data) % 4))

    def directory(self, name, perm=0o755):
        self._entry(name, stat.S_IFDIR | perm)

    def file(self, name, data, perm=0o644):
        self._entry(name, stat.S_IFREG | perm, data)

    def symlink(self, name, target):
        self._entry(name, stat.S_IFLNK | 0o777, target.encode())

    def char_device(self, name, major, minor, perm=0o600):
        self._entry(name, stat.S_IFCHR | perm, rdev=(major, minor))

    def close(self):
        self._entry("TRAILER!!!", 0)


def write_initramfs(path, busybox, applets, modules):
    """Writes the initramfs to PATH.

    busybox: path of a static busybox binary; applets: the applet names to
    link to it; modules: (file name, path) pairs in load order.
    """
    with open(path, "wb") as f:
        cpio = CpioWriter(f)
        for d in ("bin", "dev", "proc", "sys", "newroot", "owmr-run", "lib", "lib/owmr"):
            cpio.directory(d)
        cpio.char_device("dev/console", 5, 1)
        with open(busybox, "rb") as b:
            cpio.file("bin/busybox", b.read(), 0o755)
        for applet in applets:
            if applet != "busybox" and "/" not in applet:
                cpio.symlink(f"bin/{applet}", "busybox")
        names = []
        for name, src in modules:
            with open(src, "rb") as m:
                cpio.file(f"lib/owmr/{name}", m.read())
            names.append(name)
        cpio.file("lib/owmr/modules", "".join(n + "\n" for n in names).encode())
        cpio.file("init", INIT_SCRIPT.encode(), 0o755)
        cpio.close()
        f.flush()
        os.fsync(f.fileno())
