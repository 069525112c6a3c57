"""ArduSub SITL, the firmware: its command line, and starting and stopping it (by its PID) in a
temporary working folder (it leaves ``eeprom.bin`` and ``logs/`` where it runs)."""

from __future__ import annotations

import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

JSON_PORT = 9002  #: SITL sends its servo packets here (+10 per instance)
MAVLINK_TCP_PORT = 5760  #: SITL's first MAVLink serial port, TCP (+10 per instance)
PORT_STEP = 10  #: SITL moves every port by this per instance (-I N)
DEFAULT_HOME = (33.810313, -118.393867)  #: latitude, longitude [deg] (ArduPilot's own Sub SITL location)
SUB_PARM = "sub.parm"  #: ArduPilot's default Sub SITL parameters (Tools/autotest/default_params/)
#: SIGTERM, then this long [s] before SIGKILL: ArduSub SITL acts on SIGTERM in its main loop, which by then
#: waits for a physics reply that no longer comes (SIM_JSON's recv_fdm; seen here: alive 15 s after SIGTERM)
TERM_WAIT_S = 1.0
STOP_WAIT_S = 10.0  #: after SIGKILL, the longest wait for it to go [s]


def json_port(instance: int) -> int:
    """The UDP port SITL instance N sends its servo packets to."""
    return JSON_PORT + PORT_STEP * instance


def mavlink_port(instance: int) -> int:
    """SITL instance N's MAVLink TCP port."""
    return MAVLINK_TCP_PORT + PORT_STEP * instance


def find_sub_parm(binary: Path) -> Path | None:
    """ArduPilot's ``sub.parm`` for ``binary``: beside it, or in the ArduPilot tree it was built in
    (``build/sitl/bin/ardusub`` -> ``Tools/autotest/default_params/sub.parm``)."""
    here = binary.resolve().parent
    candidates = [here / SUB_PARM]
    if len(here.parents) > 2:
        candidates.append(here.parents[2] / "Tools" / "autotest" / "default_params" / SUB_PARM)
    return next((c for c in candidates if c.is_file()), None)


@dataclass(frozen=True)
class LaunchPlan:
    """How to start ArduSub SITL for one vehicle."""

    binary: Path
    instance: int
    defaults: tuple[Path, ...]  #: parameter files, later ones overriding
    home: tuple[float, float, float, float]  #: latitude, longitude [deg], altitude [m] (0: the sea surface), heading [deg]
    speedup: float = 1.0
    mavlink_udp: str | None = None  #: HOST:PORT for an extra MAVLink stream (QGroundControl listens on 14550)
    json_host: str = "127.0.0.1"

    def argv(self) -> list[str]:
        """The command line (``--model JSON``, wiping the EEPROM: ``-w``)."""
        lat, lon, alt, hdg = self.home
        args = [str(self.binary), "--model", "JSON" if self.json_host == "127.0.0.1" else f"JSON:{self.json_host}",
                "--speedup", f"{self.speedup:g}", "-I", str(self.instance), "-w",
                "--home", f"{lat:.7f},{lon:.7f},{alt:g},{hdg:g}"]
        if self.defaults:
            args += ["--defaults", ",".join(str(p) for p in self.defaults)]
        if self.mavlink_udp:
            args += ["--serial1", f"udpclient:{self.mavlink_udp}"]
        return args

    def text(self) -> str:
        """The command line as a user types it."""
        return shlex.join(self.argv())


class ArduSubProcess:
    """ArduSub SITL running in a temporary folder; :meth:`stop` ends it by its PID and removes the folder
    (its output is copied to ``log``, the run folder's ``ardusub.log``, when one is given: the run folder
    is made anew when the run starts, after ArduSub)."""

    def __init__(self, plan: LaunchPlan, log: Path | None = None) -> None:
        self.plan = plan
        self.folder = Path(tempfile.mkdtemp(prefix=f"bulletrov-ardusub{plan.instance}-"))
        self.log_path = self.folder / "ardusub.log"
        self.keep = log
        self._log = open(self.log_path, "wb")
        try:
            self.process = subprocess.Popen(plan.argv(), cwd=self.folder, stdout=self._log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL)
        except OSError:
            self._log.close()
            shutil.rmtree(self.folder, ignore_errors=True)
            raise

    @property
    def pid(self) -> int:
        return self.process.pid

    def exited(self) -> int | None:
        """Its exit code once it has ended, else None."""
        return self.process.poll()

    def stop(self) -> None:
        """SIGTERM to its PID (SIGKILL after :data:`TERM_WAIT_S`), then its folder goes."""
        try:
            if self.process.poll() is None:
                self.process.terminate()
                try:
                    self.process.wait(TERM_WAIT_S)
                except subprocess.TimeoutExpired:
                    self.process.kill()
                    self.process.wait(STOP_WAIT_S)
        finally:
            self._log.close()
            if self.keep is not None and self.keep.parent.is_dir():
                shutil.copyfile(self.log_path, self.keep)
            shutil.rmtree(self.folder, ignore_errors=True)


def plan_for(binary: Path, instance: int, vehicle_params: Sequence[Path], heading_deg: float, speedup: float,
             mavlink_udp: str | None, home: tuple[float, float] = DEFAULT_HOME) -> LaunchPlan:
    """The launch plan: ArduPilot's ``sub.parm`` (when found by the binary) then the vehicle's file."""
    sub = find_sub_parm(binary)
    defaults = tuple(p for p in ((sub,) if sub is not None else ()) + tuple(vehicle_params))
    return LaunchPlan(binary, instance, defaults, (home[0], home[1], 0.0, heading_deg % 360.0), speedup, mavlink_udp)
