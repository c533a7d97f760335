"""The guest path of ``owmr vcan``: a throwaway QEMU guest with a real SocketCAN.

The guest runs Debian's stock kernel under TCG, with no network device. The
host's root is its root, read-only over 9p; the writable folders (by default
the project folder) are 9p shares mounted read-write at the same paths; /tmp,
/var/tmp, /run and /dev/shm are tmpfs. The command's stdout and stderr are
two virtio-serial ports that QEMU writes into pipes the runner relays live;
the kernel console goes to a log file that is shown only when the guest
fails. A third port carries Ctrl-C and SIGTERM to the command's process
group, and the exit status comes back in a file of the per-run share.

Cache: the kernel and its modules (from the linux-image package that
``apt-cache depends linux-image-amd64`` names) and the initramfs are built
once into the cache directory under a lock, each published by an atomic
rename, so concurrent runners never see half a cache.
"""

import contextlib
import fcntl
import os
import re
import selectors
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from . import vcan_initramfs as initramfs
from . import vcan_mcu
from .errors import OwmrError
from .vcan_native import CommandTimeout

QEMU = "qemu-system-x86_64"
GUEST_PACKAGES = ["qemu-system-x86", "busybox-static", "kmod"]
# Bump when the layout of a cached kernel or the initramfs recipe changes.
CACHE_FORMAT = "3"
GUEST_MEMORY_MIB = int(os.environ.get("OWMR_VCAN_MEMORY_MIB", "2048"))
GUEST_CPUS = int(os.environ.get("OWMR_VCAN_CPUS", "2"))
KERNEL_ARGS = [
    "console=ttyS0",
    "quiet",
    "loglevel=4",
    "panic=-1",
    "i8042.noaux",
    "i8042.nokbd",
    "i8042.nopnp",
    "tsc=reliable",
    "no_timer_check",
    "mitigations=off",
    "rdinit=/init",
]
# How long a started command may take to stop after a forwarded signal
# before the guest is killed.
SIGNAL_GRACE_S = 10.0
# How long the guest may take to flush and power off after its command was killed.
FLUSH_GRACE_S = 15.0
# How often the runner looks for the guest's MCU requests.
SERVICE_POLL_S = 0.05
# A guest that has not started the command after this long is stuck.
BOOT_LIMIT_S = float(os.environ.get("OWMR_VCAN_BOOT_LIMIT", "300"))


def install_hint(packages):
    """The exact command that installs PACKAGES, for messages."""
    cmd = "apt-get install -y --no-install-recommends " + " ".join(packages)
    if os.geteuid() != 0:
        cmd = "sudo " + cmd
    return cmd


def cache_dir():
    """$OWMR_VCAN_CACHE, else $XDG_CACHE_HOME/owmr/vcan-guest (~/.cache/...)."""
    if os.environ.get("OWMR_VCAN_CACHE"):
        return os.path.abspath(os.environ["OWMR_VCAN_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "owmr", "vcan-guest")


def unavailable_reason():
    """None when the guest path can run here, else a sentence saying why not."""
    if shutil.which(QEMU) is None:
        return f"{QEMU} is not installed"
    return None


# ---- cache -------------------------------------------------------------------


@contextlib.contextmanager
def _locked(directory):
    os.makedirs(directory, exist_ok=True)
    with open(os.path.join(directory, ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def _run_tool(argv, what, cwd=None):
    try:
        proc = subprocess.run(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    except FileNotFoundError:
        raise OwmrError(f"{what}: {argv[0]} is not installed; run: {install_hint(GUEST_PACKAGES)}")
    if proc.returncode != 0:
        raise OwmrError(f"{what}: `{' '.join(argv)}` failed: {proc.stderr.strip() or proc.returncode}")
    return proc.stdout


def resolve_kernel_package():
    """The linux-image-VERSION package that linux-image-amd64 currently depends on."""
    out = _run_tool(["apt-cache", "depends", "linux-image-amd64"], "cannot resolve the guest kernel")
    for line in out.splitlines():
        m = re.match(r"\s*Depends:\s*<?(linux-image-(\d\S*-amd64))>?\s*$", line)
        if m:
            return m.group(1), m.group(2)
    raise OwmrError("cannot resolve the guest kernel: `apt-cache depends linux-image-amd64` names no "
                    "linux-image-VERSION package (run `apt-get update`?)")


def _apt_lists_mtime():
    mtimes = [0.0]
    for p in ("/var/lib/apt/lists", "/var/cache/apt/pkgcache.bin"):
        with contextlib.suppress(OSError):
            mtimes.append(os.stat(p).st_mtime)
    return max(mtimes)


def _kernel_dir(cache, version):
    return os.path.join(cache, f"kernel{CACHE_FORMAT}-{version}")


def _current_kernel(cache, log):
    """The kernel version to use: the one remembered in the cache unless apt
    has learned of packages since, else asks apt (about a second)."""
    memo = os.path.join(cache, "kernel-current")
    with contextlib.suppress(OSError):
        if os.stat(memo).st_mtime >= _apt_lists_mtime():
            with open(memo) as f:
                version = f.read().strip()
            if version and os.path.isdir(_kernel_dir(cache, version)):
                return version
    try:
        _, version = resolve_kernel_package()
    except OwmrError:
        prefix = os.path.basename(_kernel_dir(cache, ""))
        cached = sorted(d[len(prefix):] for d in os.listdir(cache) if d.startswith(prefix)
                        and os.path.isdir(os.path.join(cache, d)))
        if not cached:
            raise
        log(f"owmr vcan: apt cannot name the current kernel; using the cached {cached[-1]}")
        return cached[-1]
    tmp = f"{memo}.{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(version + "\n")
    os.replace(tmp, memo)
    return version


def _norm(name):
    return name.replace("-", "_")


def _load_order(modules_dep, wanted):
    """Module files (relative to lib/modules/VERSION) to insmod, dependencies
    first, from depmod's modules.dep; names in WANTED that the kernel has
    built in are skipped by the caller."""
    deps = {}
    path_of = {}
    with open(modules_dep) as f:
        for line in f:
            target, _, rest = line.partition(":")
            name = _norm(os.path.basename(target).split(".ko")[0])
            path_of[name] = target
            deps[name] = [_norm(os.path.basename(d).split(".ko")[0]) for d in rest.split()]
    order, seen = [], set()
    for top in wanted:
        if top not in path_of:
            continue
        stack = [(top, iter(deps[top]))]
        while stack:
            name, it = stack[-1]
            dep = next(it, None)
            if dep is None:
                stack.pop()
                if name not in seen:
                    seen.add(name)
                    order.append(path_of[name])
            elif dep not in seen:
                stack.append((dep, iter(deps.get(dep, []))))
    return order, set(path_of)


def _build_kernel(cache, version, log):
    """Downloads linux-image-VERSION, keeps vmlinuz and the needed modules."""
    package = f"linux-image-{version}"
    for tool in ("apt-get", "dpkg-deb", "depmod"):
        if shutil.which(tool) is None and not os.path.exists(f"/usr/sbin/{tool}") and not os.path.exists(f"/sbin/{tool}"):
            raise OwmrError(f"building the guest kernel needs {tool}; run: {install_hint(GUEST_PACKAGES)}")
    log(f"owmr vcan: building the guest cache in {cache} (downloads {package}, about 70 MB, once)")
    work = tempfile.mkdtemp(prefix="tmp-kernel-", dir=cache)
    try:
        debs = [os.path.join("/var/cache/apt/archives", f) for f in os.listdir("/var/cache/apt/archives")
                if f.startswith(package + "_") and f.endswith(".deb")] if os.path.isdir("/var/cache/apt/archives") else []
        if not debs:
            _run_tool(["apt-get", "download", package], f"cannot download {package}", cwd=work)
            debs = [os.path.join(work, f) for f in os.listdir(work) if f.endswith(".deb")]
        if not debs:
            raise OwmrError(f"cannot download {package}: apt-get left no .deb")
        tree = os.path.join(work, "tree")
        _run_tool(["dpkg-deb", "-x", sorted(debs)[-1], tree], f"cannot unpack {package}")
        depmod = shutil.which("depmod") or "/usr/sbin/depmod"
        _run_tool([depmod, "-b", tree, version], "depmod failed on the guest kernel")
        moddir = os.path.join(tree, "lib", "modules", version)
        order, known = _load_order(os.path.join(moddir, "modules.dep"), [_norm(m) for m in initramfs.GUEST_MODULES])
        builtin = set()
        with contextlib.suppress(OSError), open(os.path.join(moddir, "modules.builtin")) as f:
            builtin = {_norm(os.path.basename(l.strip()).split(".ko")[0]) for l in f}
        missing = [m for m in initramfs.GUEST_MODULES if _norm(m) not in known and _norm(m) not in builtin]
        if missing:
            raise OwmrError(f"the kernel {version} lacks the modules {', '.join(missing)}")
        out = os.path.join(work, "kernel")
        os.makedirs(os.path.join(out, "modules"))
        shutil.copy(os.path.join(tree, "boot", f"vmlinuz-{version}"), os.path.join(out, "vmlinuz"))
        with open(os.path.join(tree, "boot", f"config-{version}")) as f:
            pvh = "CONFIG_PVH=y" in f.read().split()
        vmlinux = _extract_vmlinux(os.path.join(out, "vmlinuz")) if pvh else None
        if vmlinux:
            with open(os.path.join(out, "vmlinux"), "wb") as f:
                f.write(vmlinux)
        names = []
        for rel in order:
            name = os.path.basename(rel)
            shutil.copy(os.path.join(moddir, rel), os.path.join(out, "modules", name))
            names.append(name)
        with open(os.path.join(out, "modules", "order"), "w") as f:
            f.write("".join(n + "\n" for n in names))
        os.rename(out, _kernel_dir(cache, version))
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _extract_vmlinux(bzimage):
    """The uncompressed ELF kernel inside a bzImage, or None.

    QEMU boots an ELF kernel that has a PVH entry point directly, skipping
    the firmware's real-mode set-up and the decompression, which under TCG
    take several seconds of every start.
    """
    import lzma
    import zlib
    with open(bzimage, "rb") as f:
        data = f.read()
    for magic, decompress in ((b"\xfd7zXZ\x00", lambda d: lzma.LZMADecompressor().decompress(d)),
                              (b"\x1f\x8b\x08", lambda d: zlib.decompressobj(31).decompress(d))):
        at = data.find(magic)
        if at < 0:
            continue
        with contextlib.suppress(lzma.LZMAError, zlib.error, EOFError):
            elf = decompress(data[at:])
            if elf.startswith(b"\x7fELF"):
                return elf
    return None


def _initramfs_key(version, busybox):
    import hashlib
    h = hashlib.sha256()
    st = os.stat(busybox)
    for part in (CACHE_FORMAT, version, initramfs.INIT_SCRIPT, busybox, str(st.st_size), str(int(st.st_mtime))):
        h.update(part.encode() + b"\0")
    return h.hexdigest()[:16]


def _busybox():
    for cand in (shutil.which("busybox"), "/bin/busybox", "/usr/bin/busybox"):
        if cand and os.path.exists(cand):
            return os.path.realpath(cand)
    return None


def prepare(log):
    """Returns (vmlinuz, initramfs) paths, building the cache first if needed."""
    cache = cache_dir()
    os.makedirs(cache, exist_ok=True)
    version = _current_kernel(cache, log)
    kdir = _kernel_dir(cache, version)
    if not os.path.isdir(kdir):
        with _locked(cache):
            if not os.path.isdir(kdir):
                _build_kernel(cache, version, log)
    busybox = _busybox()
    if busybox is None:
        raise OwmrError(f"the guest needs a static busybox; run: {install_hint(['busybox-static'])}")
    image = os.path.join(cache, f"initramfs-{version}-{_initramfs_key(version, busybox)}.cpio")
    if not os.path.exists(image):
        with _locked(cache):
            if not os.path.exists(image):
                applets = subprocess.run([busybox, "--list"], stdout=subprocess.PIPE, text=True, check=True).stdout.split()
                with open(os.path.join(kdir, "modules", "order")) as f:
                    names = f.read().split()
                tmp = f"{image}.tmp{os.getpid()}"
                initramfs.write_initramfs(tmp, busybox, applets,
                                          [(n, os.path.join(kdir, "modules", n)) for n in names])
                os.replace(tmp, image)
    kernel = os.path.join(kdir, "vmlinux")
    return (kernel if os.path.exists(kernel) else os.path.join(kdir, "vmlinuz")), image


# ---- one run -------------------------------------------------------------------


def _q(value):
    """A value inside a QEMU -option list: commas doubled."""
    return value.replace(",", ",,")


def _sh_quote(b):
    return b"'" + b.replace(b"'", b"'\\''") + b"'"


def command_script(argv, env, cwd):
    """The shell script the guest runs: the environment, the directory, exec."""
    lines = [b"# the command of one `owmr vcan` run", b"echo $$ >/run/owmr/pid"]
    for key, value in sorted(env.items()):
        kb = os.fsencode(key)
        if re.fullmatch(rb"[A-Za-z_][A-Za-z0-9_]*", kb):
            lines.append(b"export " + _sh_quote(kb + b"=" + os.fsencode(value)))
    mask = os.umask(0)
    os.umask(mask)
    lines.append(b"umask %03o" % mask)
    lines.append(b'[ -z "${TMPDIR:-}" ] || mkdir -p "$TMPDIR" 2>/dev/null')
    lines.append(b"cd " + _sh_quote(os.fsencode(cwd)) + b" || exit 126")
    lines.append(b"exec " + b" ".join(_sh_quote(os.fsencode(a)) for a in argv))
    return b"\n".join(lines) + b"\n"


def _set_pdeathsig():
    # The guest must not outlive the runner, even a runner killed by SIGKILL.
    import ctypes
    with contextlib.suppress(Exception):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def _write_all(fd, data):
    while data:
        try:
            n = os.write(fd, data)
        except BrokenPipeError:
            return False
        data = data[n:]
    return True


def _tail(path, lines=25):
    with contextlib.suppress(OSError), open(path, errors="replace") as f:
        return "".join(f.readlines()[-lines:]).rstrip()
    return ""


def qemu_argv(qemu, vmlinuz, image, rundir, console, out_w, err_w, ctl, order):
    """QEMU's command line for a guest: the kernel console into CONSOLE, the
    command's stdout and stderr into the descriptors OUT_W and ERR_W, the
    control FIFOs CTL.in/.out, the host root read-only, the run share RUNDIR,
    the MCU ports, and the writable folders ORDER (parents first)."""
    qargs = [
        qemu, "-nodefaults", "-no-user-config", "-no-reboot", "-display", "none", "-vga", "none",
        "-net", "none", "-M", "pc", "-accel", "tcg,thread=multi", "-cpu", os.environ.get("OWMR_VCAN_QEMU_CPU", "max"),
        "-smp", str(GUEST_CPUS), "-m", str(GUEST_MEMORY_MIB),
        "-kernel", vmlinuz, "-initrd", image, "-append", " ".join(KERNEL_ARGS),
        "-chardev", f"file,id=con,path={_q(console)}", "-serial", "chardev:con",
        "-device", "virtio-serial-pci,id=vser",
        "-chardev", f"file,id=out,path=/proc/self/fd/{out_w}",
        "-device", f"virtserialport,bus=vser.0,nr={initramfs.PORT_STDOUT},chardev=out,name=owmr.stdout",
        "-chardev", f"file,id=err,path=/proc/self/fd/{err_w}",
        "-device", f"virtserialport,bus=vser.0,nr={initramfs.PORT_STDERR},chardev=err,name=owmr.stderr",
        "-chardev", f"pipe,id=ctl,path={_q(ctl)}",
        "-device", f"virtserialport,bus=vser.0,nr={initramfs.PORT_CONTROL},chardev=ctl,name=owmr.control",
        "-device", "virtio-rng-pci",
        "-fsdev", "local,id=root,path=/,security_model=none,readonly=on,multidevs=remap",
        "-device", f"virtio-9p-pci,fsdev=root,mount_tag={initramfs.TAG_ROOT}",
        "-fsdev", f"local,id=run,path={_q(rundir)},security_model=none",
        "-device", f"virtio-9p-pci,fsdev=run,mount_tag={initramfs.TAG_RUN}",
    ]
    qargs += vcan_mcu.qemu_args(rundir)
    for i, d in enumerate(order):
        qargs += ["-fsdev", f"local,id=rw{i},path={_q(d)},security_model=none,multidevs=remap",
                  "-device", f"virtio-9p-pci,fsdev=rw{i},mount_tag={initramfs.TAG_WRITABLE.format(i)}"]
    return qargs


def run(argv, channels, writable, cwd, env, timeout, log, stdout_fd=1, stderr_fd=2,
        share_files=None, extra_args=()):
    """Boots the guest, runs ARGV in it, returns its exit status.

    SHARE_FILES ({name: text}) go into the run share besides the command
    (a bus session's tmpfs and rwcache, see vcan_initramfs); EXTRA_ARGS are
    added to QEMU's command line."""
    qemu = shutil.which(QEMU)
    if qemu is None:
        raise OwmrError(f"{QEMU} is not installed; run: {install_hint(GUEST_PACKAGES)}")
    for d in writable:
        if not os.path.isdir(d):
            raise OwmrError(f"--writable {d}: no such directory")
    vmlinuz, image = prepare(log)
    rundir = tempfile.mkdtemp(prefix="owmr-vcan-")
    fds = []
    try:
        with open(os.path.join(rundir, "cmd.sh"), "wb") as f:
            f.write(command_script(argv, env, cwd))
        with open(os.path.join(rundir, "channels"), "w") as f:
            f.write("".join(c + "\n" for c in channels))
        # Parents before children, so a nested folder is mounted over its parent.
        order = sorted(writable, key=lambda d: d.count(os.sep))
        with open(os.path.join(rundir, "writable"), "w") as f:
            f.write("".join(f"{initramfs.TAG_WRITABLE.format(i)} {d}\n" for i, d in enumerate(order)))
        for name, text in (share_files or {}).items():
            with open(os.path.join(rundir, name), "w") as f:
                f.write(text)
        ctl = os.path.join(rundir, "ctl")
        os.mkfifo(ctl + ".in")
        os.mkfifo(ctl + ".out")
        mcus = vcan_mcu.Service(rundir)
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        fds += [out_r, err_r]
        console = os.path.join(rundir, "console.log")
        qargs = qemu_argv(qemu, vmlinuz, image, rundir, console, out_w, err_w, ctl, order) + list(extra_args)
        with open(os.path.join(rundir, "qemu.log"), "wb") as qlog:
            proc = subprocess.Popen(qargs, stdin=subprocess.DEVNULL, stdout=qlog, stderr=qlog,
                                    pass_fds=(out_w, err_w), preexec_fn=_set_pdeathsig)
        os.close(out_w)
        os.close(err_w)
        try:
            outcome = _relay(proc, {out_r: stdout_fd, err_r: stderr_fd}, ctl, timeout, mcus.poll)
        finally:
            mcus.close()
        return _result(proc, outcome, rundir, timeout)
    finally:
        for fd in fds:
            with contextlib.suppress(OSError):
                os.close(fd)
        shutil.rmtree(rundir, ignore_errors=True)


def _relay(proc, streams, ctl, timeout, service):
    """Copies the guest's output until QEMU exits, forwards signals,
    calls SERVICE() often (the MCU requests, owmr.vcan_mcu) and
    enforces the limits. Returns None, ("timeout",), ("boot",),
    ("forwarded", n) (the command got signal n and ended on its own) or
    ("signal", n) (it was killed after signal n)."""
    boot_deadline = time.monotonic() + BOOT_LIMIT_S
    deadline = None  # the command's, once it runs
    sel = selectors.DefaultSelector()
    for fd in streams:
        sel.register(fd, selectors.EVENT_READ)
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_w, False)
    os.set_blocking(wake_r, False)
    sel.register(wake_r, selectors.EVENT_READ)
    # QEMU holds both FIFOs open read-write; so do we, so no open blocks.
    ctl_in = os.open(ctl + ".in", os.O_RDWR | os.O_NONBLOCK)
    ctl_out = os.open(ctl + ".out", os.O_RDWR | os.O_NONBLOCK)
    sel.register(ctl_out, selectors.EVENT_READ)
    caught = []
    old_wakeup = signal.set_wakeup_fd(wake_w)
    forwarded = {signal.SIGINT: "INT", signal.SIGTERM: "TERM", signal.SIGHUP: "HUP"}
    old_handlers = {s: signal.signal(s, lambda n, _f: caught.append(n)) for s in forwarded}
    outcome = None
    started = False
    # Stopping a running command: 1 = signal forwarded, 2 = SIGKILL sent to
    # its process group (the guest then flushes the writable folders and
    # powers off), 3 = QEMU killed. next_stage_at escalates when nothing
    # happens in time.
    stage = 0
    next_stage_at = None

    def escalate(now):
        nonlocal stage, next_stage_at
        if stage < 2 and started:
            with contextlib.suppress(OSError):
                os.write(ctl_in, b"KILL\n")
            stage, next_stage_at = 2, now + FLUSH_GRACE_S
        else:
            stage, next_stage_at = 3, None
            proc.kill()

    try:
        open_streams = dict(streams)
        while open_streams or proc.poll() is None:
            now = time.monotonic()
            limits = [SERVICE_POLL_S, (deadline or boot_deadline) - now]
            if next_stage_at is not None:
                limits.append(next_stage_at - now)
            if not open_streams:
                # QEMU still running with its ports closed: only while it exits.
                limits.append(0.05)
            for key, _ in sel.select(max(0.0, min(limits))):
                fd = key.fd
                if fd == wake_r:
                    with contextlib.suppress(BlockingIOError):
                        os.read(wake_r, 512)
                    continue
                if fd == ctl_out:
                    with contextlib.suppress(BlockingIOError):
                        if b"started" in os.read(ctl_out, 512) and not started:
                            started = True
                            deadline = time.monotonic() + timeout if timeout is not None else float("inf")
                    continue
                data = os.read(fd, 65536)
                if not data:
                    sel.unregister(fd)
                    del open_streams[fd]
                    continue
                if not _write_all(open_streams[fd], data):
                    open_streams[fd] = os.open(os.devnull, os.O_WRONLY)
            now = time.monotonic()
            while caught:
                n = caught.pop(0)
                if proc.poll() is not None:
                    continue
                if outcome is None or outcome[0] == "forwarded":
                    outcome = ("forwarded", n) if started and stage == 0 else ("signal", n)
                if started and stage == 0:
                    # First signal: to the command, like a terminal's Ctrl-C.
                    with contextlib.suppress(OSError):
                        os.write(ctl_in, (forwarded[n] + "\n").encode())
                    stage, next_stage_at = 1, now + SIGNAL_GRACE_S
                else:
                    escalate(now)
            if proc.poll() is None:
                if not started and now >= boot_deadline:
                    outcome = ("boot",)
                    escalate(now)
                elif deadline is not None and now >= deadline and stage < 2:
                    outcome = ("timeout",)
                    escalate(now)
                elif next_stage_at is not None and now >= next_stage_at:
                    if outcome and outcome[0] == "forwarded":
                        outcome = ("signal", outcome[1])
                    escalate(now)
            service()
    finally:
        signal.set_wakeup_fd(old_wakeup)
        for s, h in old_handlers.items():
            signal.signal(s, h)
        for fd in (wake_r, wake_w, ctl_in, ctl_out):
            os.close(fd)
        sel.close()
    proc.wait()
    return outcome


def _result(proc, outcome, rundir, timeout):
    if outcome and outcome[0] == "timeout":
        raise CommandTimeout(f"timeout: the command did not finish within {timeout:g} s; killed the guest")
    if outcome and outcome[0] == "boot":
        console = _tail(os.path.join(rundir, "console.log"))
        raise OwmrError(f"the guest did not start the command within {BOOT_LIMIT_S:g} s; killed it"
                        + (f"\n--- last kernel messages:\n{console}" if console else ""))
    if outcome and outcome[0] == "signal":
        n = outcome[1]
        print(f"owmr vcan: killed the command after signal {signal.Signals(n).name}", file=sys.stderr)
        return 128 + n
    status_file = os.path.join(rundir, "status")
    with contextlib.suppress(OSError, ValueError), open(status_file) as f:
        return int(f.read().strip())
    reason = _tail(os.path.join(rundir, "error"), 5)
    qlog = _tail(os.path.join(rundir, "qemu.log"))
    console = _tail(os.path.join(rundir, "console.log"))
    msg = f"the guest stopped before the command finished (qemu exit status {proc.returncode})"
    if reason:
        msg += f": {reason}"
    if qlog:
        msg += f"\n--- qemu:\n{qlog}"
    if console:
        msg += f"\n--- last kernel messages:\n{console}"
    raise OwmrError(msg)
