#!/usr/bin/env python3
"""End-to-end smoke test of the protocol server under QEMU (no Rust host needed).

Boots the firmware ELF on qemu-system-arm with UART0 on a unix socket (exactly as the host
does), then speaks hil-protocol by hand: postcard -> CRC-32C (LE) -> COBS -> 0x00. The
encoder is checked against hil-protocol's golden vector `testdata/host_hello.hex` first.

Usage (from firmware/):  python3 scripts/qemu_smoke.py [ELF]
An ELF under target/thumbv7em-none-eabihf/ (the STM32F405 image) boots on `netduinoplus2`.
Exit code 0 when every reply is the expected one. With FLYBRAIN_DUMP=FILE, every reply
frame is also written to FILE as one hex line. QEMU's stdout (the firmware's defmt log) goes
to FLYBRAIN_LOG=FILE if set (decode it with `host-sim firmware-log FILE --elf ELF`), else
nowhere.
"""

import os
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ELF = os.path.join(HERE, "..", "target", "thumbv7m-none-eabi", "release", "flybrain-firmware")
TESTDATA = os.path.join(HERE, "..", "..", "hil-protocol", "testdata")

PROTOCOL_VERSION = 2
ODORS, SONARS, MAX_DETECTIONS = 2, 16, 8


def crc32c(data: bytes) -> int:
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def cobs_encode(data: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block.clear()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block.clear()
    out += bytes([len(block) + 1]) + block
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        out += data[i + 1 : i + code]
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def frame(payload: bytes) -> bytes:
    return cobs_encode(payload + crc32c(payload).to_bytes(4, "little")) + b"\x00"


def varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def zigzag(n: int) -> int:
    return (n << 1) ^ (n >> 63)


class Reader:
    def __init__(self, data: bytes):
        self.data, self.i = data, 0

    def u8(self) -> int:
        self.i += 1
        return self.data[self.i - 1]

    def uv(self) -> int:
        n, shift = 0, 0
        while True:
            b = self.u8()
            n |= (b & 0x7F) << shift
            shift += 7
            if not b & 0x80:
                return n

    def iv(self) -> int:
        n = self.uv()
        return (n >> 1) ^ -(n & 1)


def hello(schema: int, protocol: int = PROTOCOL_VERSION) -> bytes:
    return frame(b"\x00" + varint(protocol) + varint(schema))


def configure(preset: int, seed: int) -> bytes:
    return frame(b"\x01" + varint(preset) + varint(seed))


def sensors(seq: int = 0, battery: int = 0) -> bytes:
    body = varint(seq) + b"\x00\x00\x00"  # seq, odometry x, y, heading
    body += b"\x00" * ODORS + b"\x00\x00" + varint(battery)  # odor, punishment, reward, battery
    body += b"\x00" + varint(5000) * SONARS + b"\x00"  # no detections, no echo, no contact
    return frame(b"\x02" + body)


def query(kind: int) -> bytes:
    return frame(b"\x03" + varint(kind))


RESET = frame(b"\x04")
ERRORS = ["VersionMismatch", "SchemaMismatch", "NotConfigured", "BadFrame", "Unsupported"]
STOPS = ["SensorTimeout", "Panic"]


def golden(name: str) -> bytes:
    with open(os.path.join(TESTDATA, name + ".hex")) as f:
        text = "".join(line for line in f if not line.startswith("#"))
    return bytes.fromhex(text)


def decode_reply(raw: bytes):
    dec = cobs_decode(raw)
    payload, crc = dec[:-4], int.from_bytes(dec[-4:], "little")
    if crc32c(payload) != crc:
        raise ValueError("bad CRC in reply")
    r = Reader(payload)
    tag = r.uv()
    if tag == 0:
        return ("HelloAck", dict(protocol=r.uv(), schema=r.uv(), build_id=r.uv(),
                                 max_frame=r.uv(), max_detections=r.u8(), failsafe_ms=r.uv()))
    if tag == 1:
        cmd = dict(turn=r.iv(), forward_mm=r.iv(), speed_mm_s=r.uv(), behavior=r.uv(),
                   reason=r.uv())
        tel = dict(seq=r.uv(), robot_step=r.uv())
        return ("Command", cmd, tel, len(raw))
    if tag == 2:
        n = r.uv()
        return ("Report", [(r.u8(), r.iv(), r.iv()) for _ in range(n)])
    if tag == 3:
        return ("Digest", r.uv())
    if tag == 4:
        return ("Error", ERRORS[r.uv()])
    if tag == 5:
        return ("Stop", STOPS[r.uv()])
    raise ValueError(f"unknown CoreMsg tag {tag}")


class Link:
    def __init__(self, elf: str):
        self.dir = tempfile.mkdtemp(prefix="flybrain-")
        self.path = os.path.join(self.dir, "uart0.sock")
        # The STM32F405 image (thumbv7em) runs on the Netduino Plus 2, which sets its CPU.
        machine = (["-machine", "netduinoplus2"] if "thumbv7em-none-eabihf" in elf
                   else ["-cpu", "cortex-m3", "-machine", "lm3s6965evb"])
        self.qemu = subprocess.Popen(
            ["qemu-system-arm", *machine, "-nographic", "-monitor", "none", "-semihosting-config", "enable=on,target=native",
             "-chardev", f"socket,id=u0,path={self.path},server=on,wait=on",
             "-serial", "chardev:u0", "-kernel", elf],
            stdin=subprocess.DEVNULL,
            stdout=open(os.environ["FLYBRAIN_LOG"], "wb") if os.environ.get("FLYBRAIN_LOG")
            else subprocess.DEVNULL)
        start = time.time()
        while True:
            try:
                self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                self.sock.connect(self.path)
                break
            except OSError:
                if time.time() - start > 10:
                    self.close()
                    raise
                time.sleep(0.02)
        self.sock.settimeout(5.0)
        if "thumbv7em-none-eabihf" in elf:
            # The STM32's USART drops what arrives before the firmware enables it (UE, RE),
            # as on silicon; QEMU boots the firmware only once the socket is connected.
            time.sleep(0.2)
        self.buf = b""
        self.replies = []

    def request(self, data: bytes):
        self.sock.sendall(data)
        return self.buf_reply()

    def buf_reply(self):
        while b"\x00" not in self.buf:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise EOFError("firmware closed the UART")
            self.buf += chunk
        raw, self.buf = self.buf.split(b"\x00", 1)
        self.replies.append(raw + b"\x00")
        return decode_reply(raw)

    def close(self):
        self.qemu.kill()
        self.qemu.wait()


def main() -> int:
    elf = sys.argv[1] if len(sys.argv) > 1 else ELF
    gold = golden("host_hello")
    schema = Reader(cobs_decode(gold[:-1])[:-4])
    schema.uv(), schema.uv()
    schema = schema.uv()
    assert hello(schema) == gold, "encoder does not match hil-protocol's golden vector"
    assert configure(3, 0x5EED_0000_0000_0042) == golden("host_configure")

    link = Link(elf)
    failures = 0

    def check(name, data, expect):
        nonlocal failures
        t0 = time.time()
        reply = link.request(data)
        ok = expect(reply)
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {reply} ({(time.time() - t0) * 1e3:.1f} ms)")

    try:
        link.sock.sendall(b"\x00")  # flush, as the host does: no reply
        check("Sensors before Configure", sensors(), lambda r: r == ("Error", "NotConfigured"))
        check("Hello, wrong protocol", hello(schema, 99), lambda r: r == ("Error", "VersionMismatch"))
        check("Hello, wrong schema", hello(schema ^ 1), lambda r: r == ("Error", "SchemaMismatch"))
        check("Hello", hello(schema),
              lambda r: r[0] == "HelloAck" and r[1]["protocol"] == PROTOCOL_VERSION
              and r[1]["schema"] == schema and r[1]["max_detections"] == MAX_DETECTIONS)
        link.sock.sendall(configure(3, 1))  # Rescue, seed 1: no reply
        for seq in range(3):
            check(f"Sensors seq {seq}", sensors(seq, battery=10_000),
                  lambda r, seq=seq: r[0] == "Command" and r[2]["seq"] == seq
                  and r[2]["robot_step"] == seq + 1)
        check("Query Digest", query(1), lambda r: r[0] == "Digest")
        check("Query Targets", query(0), lambda r: r[0] == "Report")
        check("corrupted frame", frame(b"\x02")[:-3] + b"\x55\x00",
              lambda r: r == ("Error", "BadFrame"))
        check("undecodable payload", frame(b"\x09"), lambda r: r == ("Error", "BadFrame"))
        link.sock.sendall(configure(4, 7))  # BsnTest: the 4-drive brain
        reply = link.request(sensors(0, battery=5_000))
        if reply == ("Error", "Unsupported"):  # built without the `bsn-test` feature
            print("skip BsnTest: Configure answered Error(Unsupported)")
            reply = link.buf_reply()
            failures += reply != ("Error", "NotConfigured")
        else:
            ok = reply[0] == "Command" and reply[2]["robot_step"] == 1
            failures += not ok
            print(f"{'ok  ' if ok else 'FAIL'} BsnTest Sensors: {reply}")
        link.sock.sendall(RESET)
        check("Query after Reset", query(1), lambda r: r == ("Error", "NotConfigured"))
        n, t0 = 200, time.time()
        link.sock.sendall(configure(3, 1))
        for seq in range(n):
            r = link.request(sensors(seq, battery=10_000))
            if r[0] != "Command" or r[2]["seq"] != seq:
                failures += 1
                print(f"FAIL step {seq}: {r}")
                break
        print(f"ok   {n} Rescue steps: {(time.time() - t0) / n * 1e3:.2f} ms per round trip")
        t0 = time.time()  # silence: the fail-safe stops once
        reply = link.buf_reply()
        ok = reply == ("Stop", "SensorTimeout") and 0.45 < time.time() - t0 < 1.0
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} silence: {reply} after {(time.time() - t0) * 1e3:.0f} ms")
        check("Sensors after the stop", sensors(n, battery=10_000),
              lambda r: r[0] == "Command" and r[2]["seq"] == n)
    finally:
        link.close()
        dump = os.environ.get("FLYBRAIN_DUMP")
        if dump:  # every reply frame as one hex line, for a decoder on the Rust side
            with open(dump, "w") as f:
                f.writelines(r.hex() + "\n" for r in link.replies)
    print("PASS" if failures == 0 else f"{failures} FAILED")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
