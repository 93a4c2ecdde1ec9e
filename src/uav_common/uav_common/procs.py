"""
Start, watch and stop child processes by PID; clean Fast DDS shared memory they leave behind.

Pure stdlib (no ROS import): used by the orchestrator and by the tests that start nodes. Only
processes started here are ever signalled, by their own PID.
"""

import fcntl
import os
from pathlib import Path
import signal
import socket
import subprocess
import threading
import time

SHM_DIR = Path('/dev/shm')
#: Linux prctl option: deliver a signal to this process when its parent dies.
PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid):
    """
    Make this process receive SIGTERM when ``parent_pid`` (its parent) dies (Linux prctl).

    For worker pools (``ProcessPoolExecutor(initializer=die_with_parent,
    initargs=(os.getpid(),))``): a batch run ended by a signal leaves no worker behind.
    Exits at once when the parent is already gone.
    """
    _die_with_parent(parent_pid)()


def _die_with_parent(parent_pid):
    """
    Return a ``preexec_fn`` that makes the child receive SIGTERM when its parent dies.

    Whatever ends the parent (SIGKILL, a crash, a closed pipe), the kernel signals the child,
    so no node outlives ``uav-mission``. A parent that died before the call was made is caught
    by comparing the parent pid. A no-op where prctl is not available (not Linux).

    """
    def set_death_signal():
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        except (OSError, AttributeError):
            return
        if os.getppid() != parent_pid:
            os._exit(1)
    return set_death_signal


class Child:
    """
    One child process whose stdout and stderr are collected line by line.

    Lines go to ``self.lines`` (all of them), to an optional log file and to an optional
    ``echo(name, line)`` callback (the orchestrator prefixes them with the node's name).

    """

    def __init__(self, name, argv, env, log_path=None, echo=None, cwd=None):
        self.name = name
        self.argv = list(argv)
        self.lines = []
        self._echo = echo
        self._log = open(log_path, 'a', buffering=1) if log_path else None  # noqa: SIM115
        self._lock = threading.Lock()
        self.proc = subprocess.Popen(
            self.argv, env=env, cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, bufsize=1, start_new_session=True,
            preexec_fn=_die_with_parent(os.getpid()))
        self.started = time.monotonic()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    @property
    def pid(self):
        return self.proc.pid

    def _read(self):
        for raw in self.proc.stdout:
            line = raw.rstrip('\n')
            with self._lock:
                self.lines.append(line)
            if self._log:
                self._log.write(line + '\n')
            if self._echo:
                self._echo(self.name, line)

    def output(self):
        """Return everything printed so far, as one string."""
        with self._lock:
            return '\n'.join(self.lines)

    def tail(self, n=20):
        with self._lock:
            return self.lines[-n:]

    def poll(self):
        return self.proc.poll()

    def wait_for_line(self, predicate, timeout):
        """Wait until a printed line satisfies ``predicate``; return it, or None at timeout."""
        deadline = time.monotonic() + timeout
        seen = 0
        while time.monotonic() < deadline:
            with self._lock:
                new = self.lines[seen:]
                seen = len(self.lines)
            for line in new:
                if predicate(line):
                    return line
            if self.proc.poll() is not None and seen == len(self.lines):
                self._reader.join(timeout=1.0)
                with self._lock:
                    if seen == len(self.lines):
                        return None
            time.sleep(0.02)
        return None

    def stop(self, grace=5.0):
        """
        SIGINT, wait ``grace`` seconds, then SIGTERM, then SIGKILL. Return the exit code.

        Only this child's PID is signalled. Shared memory a killed child left is removed.

        """
        if self.proc.poll() is None:
            for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0),
                              (signal.SIGKILL, 5.0)):
                try:
                    self.proc.send_signal(sig)
                except ProcessLookupError:
                    break
                try:
                    self.proc.wait(timeout=wait)
                    break
                except subprocess.TimeoutExpired:
                    continue
        code = self.proc.wait()
        self._reader.join(timeout=2.0)
        if self._log:
            self._log.close()
            self._log = None
        if code == -signal.SIGKILL:
            clean_orphan_shm()
        return code


def clean_orphan_shm(shm_dir=SHM_DIR, min_age=1.0):
    """
    Remove Fast DDS segments in ``shm_dir`` whose owner is dead; return how many were removed.

    A segment ``fastrtps_X`` has a lock file ``fastrtps_X_el``; if that file can be locked
    exclusively no live process holds it (TOOLCHAIN.md), so both files can go. Lock files
    younger than ``min_age`` seconds are left alone: a process that is starting has created its
    file but may not hold the lock yet. Then the files without a lock that no process maps
    (:func:`_clean_unmapped`).

    """
    return _clean(Path(shm_dir), min_age)[0]


def settle_orphan_shm(shm_dir=SHM_DIR, min_age=1.0, wait=1.5):
    """
    :func:`clean_orphan_shm`, then again once the orphans it had to spare for their age are old.

    For a process whose children are all gone (uav-mission on its way out): the port segments
    of a node that died are written by the others until they stop, so at the first pass they
    can be younger than ``min_age`` and are spared; if any unowned file was spared so, wait
    (at most ``wait`` seconds) until it is ``min_age`` old and clean once more.
    Returns how many files were removed.
    """
    removed, spared = _clean(Path(shm_dir), min_age)
    if spared > 0.0:
        time.sleep(min(wait, spared + 0.05))
        removed += _clean(Path(shm_dir), min_age)[0]
    return removed


def _clean(shm_dir, min_age):
    """Return (files removed, seconds until the youngest orphan spared for its age is old)."""
    removed = 0
    now = time.time()
    for lock in shm_dir.glob('fastrtps_*_el'):
        try:
            if now - lock.stat().st_mtime < min_age:
                continue
        except OSError:
            continue
        try:
            with open(lock, 'rb') as fh:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                segment = lock.with_name(lock.name[:-3])
                # a port segment also has its named semaphore (sem.fastrtps_portN_mutex)
                mutex = lock.with_name(f'sem.{segment.name}_mutex')
                for path in (segment, mutex, lock):
                    try:
                        os.unlink(path)
                        removed += 1
                    except FileNotFoundError:
                        pass
        except OSError:
            continue
    more, spared = _clean_unmapped(shm_dir, now, min_age)
    return removed + more, spared


def _mapped_shm_files():
    """Names of the /dev/shm files some live process has mapped (from /proc/*/maps)."""
    names = set()
    for maps in Path('/proc').glob('[0-9]*/maps'):
        try:
            text = maps.read_text()
        except OSError:            # the process ended, or it is not ours to read
            continue
        for line in text.splitlines():
            i = line.find('/dev/shm/')
            if i >= 0:
                names.add(line[i + len('/dev/shm/'):].split(' ')[0])
    return names


def _clean_unmapped(shm_dir, now, min_age):
    """
    Remove Fast DDS files left without a lock file (a SIGKILLed port owner's) and unmapped.

    A live user of a port segment or of its named semaphore maps it, so a ``fastrtps_*`` or
    ``sem.fastrtps_*`` file that has no ``_el`` lock file and that no process maps is an
    orphan; it is removed once ``min_age`` old. Returns (removed, spared): spared the seconds
    until the youngest orphan left for its age is ``min_age`` old (0.0: none left).
    """
    candidates = [p for p in list(shm_dir.glob('fastrtps_*')) + list(shm_dir.glob(
        'sem.fastrtps_*')) if not p.name.endswith('_el')]
    if not candidates:
        return 0, 0.0
    mapped = _mapped_shm_files() if shm_dir == Path(SHM_DIR) else set()
    removed, spared = 0, 0.0
    for path in candidates:
        base = path.name[4:] if path.name.startswith('sem.') else path.name
        base = base[:-len('_mutex')] if base.endswith('_mutex') else base
        try:
            if path.name in mapped or (shm_dir / f'{base}_el').exists():
                continue
            age = now - path.stat().st_mtime
            if age < min_age:
                spared = max(spared, min_age - age)
                continue
            os.unlink(path)
            removed += 1
        except OSError:
            continue
    return removed, spared


#: /proc/net tables: (protocol, file, address width in hex digits)
_NET_TABLES = (('udp', 'udp', 8), ('udp', 'udp6', 32), ('tcp', 'tcp', 8), ('tcp', 'tcp6', 32))
#: TCP state of a listening socket in /proc/net/tcp
TCP_LISTEN = 0x0A


def process_sockets(pid, proc=Path('/proc')):
    """
    Return the internet sockets process ``pid`` holds: [(protocol, address, port, state)].

    Read from /proc (no ``ss`` needed): the process's socket inodes from ``fd/``, their local
    address from ``net/{udp,udp6,tcp,tcp6}``. ``state`` is the kernel's (``TCP_LISTEN`` for a
    listening TCP socket). Used by the tests that prove the stack binds loopback only.
    """
    inodes = set()
    for fd in (proc / str(pid) / 'fd').iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(target[8:-1])
    out = []
    for proto, table, width in _NET_TABLES:
        try:
            lines = (proc / 'net' / table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) < 10 or fields[9] not in inodes:
                continue
            addr_hex, port_hex = fields[1].split(':')
            raw = bytes.fromhex(addr_hex)
            # /proc prints each 32-bit word in host (little-endian) order
            raw = b''.join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
            family = socket.AF_INET if width == 8 else socket.AF_INET6
            out.append((proto, socket.inet_ntop(family, raw), int(port_hex, 16),
                        int(fields[3], 16)))
    return out
