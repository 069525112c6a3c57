"""ArduPilot SITL's JSON physics interface (libraries/SITL/SIM_JSON.cpp): the servo packet SITL sends
and the state the physics answers with. Pure: bytes in, bytes out.

Servo packet, little-endian: ``uint16 magic, uint16 frame_rate [Hz], uint32 frame_count, uint16
pwm[16]`` (magic 18458, 40 bytes) or ``pwm[32]`` (magic 29569, 72 bytes, ``SERVO_32_ENABLE``). The
reply is one JSON object between newlines; SITL's parser is sscanf-based, so keys and values are
written with no spaces: ``"key":[a,b,c]``.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Sequence

MAGIC_16 = 18458  #: servo packet with 16 PWM values
MAGIC_32 = 29569  #: servo packet with 32 PWM values (SERVO_32_ENABLE 1)
_HEADER = struct.Struct("<HHI")
_PACKETS = {MAGIC_16: (16, struct.Struct("<HHI16H")), MAGIC_32: (32, struct.Struct("<HHI32H"))}
MAX_FRAME_RATE_HZ = 100_000  #: a frame rate beyond this is not SITL's
#: datagram length -> (magic, unpack -> (magic, frame rate, frame count, pwm...)): the bridge's per-frame
#: path (:func:`parse_servo_packet` says why anything else is refused)
BY_SIZE = {fmt.size: (magic, fmt.unpack) for magic, (_, fmt) in _PACKETS.items()}


@dataclass(frozen=True)
class ServoPacket:
    """One frame of SITL's servo outputs."""

    frame_rate_hz: int
    frame_count: int
    pwm_us: tuple[int, ...]  #: 16 or 32 servo outputs [us]; 1500 stop, 0 an output not in use


@dataclass(frozen=True)
class Refused:
    """A datagram that is not a servo packet: why (``foreign``: not SITL's at all; ``malformed``: SITL's
    magic with the wrong length or an impossible frame rate)."""

    kind: str  #: "foreign" | "malformed"
    reason: str


def parse_servo_packet(data: bytes) -> ServoPacket | Refused:
    """The servo packet in ``data``, or why it is refused (never raises)."""
    if len(data) < _HEADER.size:
        return Refused("foreign", f"{len(data)} bytes, shorter than a servo packet's header")
    magic, rate, count = _HEADER.unpack_from(data)
    layout = _PACKETS.get(magic)
    if layout is None:
        return Refused("foreign", f"magic {magic} (SITL's are {MAGIC_16} and {MAGIC_32})")
    n, fmt = layout
    if len(data) != fmt.size:
        return Refused("malformed", f"{len(data)} bytes with magic {magic} (expected {fmt.size})")
    if not 0 < rate <= MAX_FRAME_RATE_HZ:
        return Refused("malformed", f"frame rate {rate} Hz")
    values = fmt.unpack(data)
    return ServoPacket(rate, count, values[3:3 + n])


def servo_packet(frame_rate_hz: int, frame_count: int, pwm_us: Sequence[int]) -> bytes:
    """The bytes SITL sends for these servo outputs (16 or 32 of them): for tests and tools."""
    n = len(pwm_us)
    magic = MAGIC_16 if n == 16 else MAGIC_32 if n == 32 else None
    if magic is None:
        raise ValueError(f"a servo packet has 16 or 32 PWM values, got {n}")
    return _PACKETS[magic][1].pack(magic, frame_rate_hz, frame_count, *pwm_us)


#: the reply without rangefinders, as SITL stores each field (SIM_JSON.h): the timestamp and the position
#: are doubles (17 significant digits read back exactly), gyro, accel_body, velocity and the quaternion
#: floats (9 digits read back a float exactly); a fixed format, cheaper than ``repr`` of each number
REPLY_FORMAT = (b'\n{"timestamp":%.17g,"imu":{"gyro":[%.9g,%.9g,%.9g],"accel_body":[%.9g,%.9g,%.9g]},'
                b'"position":[%.17g,%.17g,%.17g],"velocity":[%.9g,%.9g,%.9g],"quaternion":[%.9g,%.9g,%.9g,%.9g]')
REPLY_VALUES = 17  #: numbers in :data:`REPLY_FORMAT`
_RANGE = tuple(b',"rng_%d":%%.9g' % (i + 1) for i in range(6))  #: SITL reads rng_1..rng_6 (floats)


def reply_format(ranges_m: Sequence[float | None] = ()) -> bytes:
    """:data:`REPLY_FORMAT` completed with the rangefinders' text (None: no echo, the key left out) and the
    closing brace: one %-format of the 17 numbers then writes the whole reply (the bridge keeps it while
    the rangefinders have not measured anew). ValueError for a distance that is not finite."""
    tail = b""
    for i, r in enumerate(ranges_m):
        if r is not None:
            if not math.isfinite(r):
                raise ValueError(f"a SITL reply carries finite numbers only, got rng_{i + 1} = {r}")
            tail += _RANGE[i] % r
    return REPLY_FORMAT + tail + b"}\n"


def reply_bytes(values: tuple[float, ...], ranges_m: Sequence[float | None] = ()) -> bytes:
    """The reply from :data:`REPLY_FORMAT`'s 17 numbers in order (timestamp, gyro, accel, position,
    velocity, quaternion) and the rangefinders (None: no echo, the key left out). ValueError for a
    number that is not finite (SITL's parser would read garbage)."""
    return fill_reply(reply_format(ranges_m), values)


def fill_reply(fmt: bytes, values: tuple[float, ...]) -> bytes:
    """The reply: ``fmt`` (:func:`reply_format`) filled with the 17 numbers; ValueError for one that is
    not finite."""
    if not math.isfinite(sum(values)):  # nan or inf anywhere (a sum of finite SITL values cannot overflow)
        raise ValueError(f"a SITL reply carries finite numbers only, got {values}")
    return fmt % values


def state_reply(timestamp_s: float, gyro_frd: Sequence[float], accel_frd: Sequence[float],
                position_ned: Sequence[float], velocity_ned: Sequence[float], q_ned_frd: Sequence[float],
                ranges_m: Sequence[float | None] = ()) -> bytes:
    """The JSON reply, between newlines, with no spaces (:func:`reply_bytes` from named parts).

    Parameters
    ----------
    timestamp_s
        Physics time [s] (SITL's clock advances by its increments).
    gyro_frd, accel_frd
        Angular rate [rad/s] and specific force [m/s^2] in the IMU's axes (body FRD for a level
        mount; at rest and level the specific force is (0, 0, -g)).
    position_ned, velocity_ned
        Position [m] from home and velocity [m/s], world NED.
    q_ned_frd
        Attitude quaternion body FRD -> world NED (w, x, y, z).
    ranges_m
        Rangefinder distances [m] as ``rng_1``, ``rng_2``, ...; None: no echo (the key is left out).

    Raises ValueError for a number that is not finite or a vector of the wrong length.
    """
    values = (float(timestamp_s), *map(float, gyro_frd), *map(float, accel_frd), *map(float, position_ned),
              *map(float, velocity_ned), *map(float, q_ned_frd))
    if len(values) != REPLY_VALUES or len(ranges_m) > len(_RANGE):
        raise ValueError(f"a SITL reply has 3 + 3 + 3 + 3 + 4 numbers after the timestamp and at most 6 "
                         f"rangefinders, got {len(values) - 1} and {len(ranges_m)}")
    return reply_bytes(values, [None if r is None else float(r) for r in ranges_m])


def steps_per_frame(frame_rate_hz: int, dt: float) -> int:
    """Physics steps of ``dt`` [s] per SITL frame at ``frame_rate_hz``: the nearest whole number, at
    least one (SITL adapts its frame rate to the time each reply advances)."""
    return max(1, int(round(1.0 / (frame_rate_hz * dt))))
