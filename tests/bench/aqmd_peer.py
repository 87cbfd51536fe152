#!/usr/bin/env python3
"""A stand-in for the AQMD3610NS driver: a pymodbus server holding its registers, over Modbus-TCP
on loopback or Modbus-RTU on a pseudo-terminal pair (8N1: a pty refuses parity). Used by magdamp-bench's tests.

Prints one line, `PORT <tcp port or pty path>`, once it listens; then logs every register write
as a JSON line {"t": seconds, "register": n, "value": word} to --log. A write to the set value
0x0040 sets the measured current 0x0011 to one tenth of it (0.01 A units), so read-backs can be
checked. --delay makes every request take that long (a slow link).
"""

import argparse
import asyncio
import json
import os
import select
import sys
import threading
import time
import tty

from pymodbus.datastore import ModbusSequentialDataBlock, ModbusServerContext, ModbusSlaveContext
from pymodbus.framer import FramerType
from pymodbus.server import StartAsyncSerialServer, StartAsyncTcpServer

SET_VALUE = 0x0040
CURRENT = 0x0011


class DriverRegisters(ModbusSequentialDataBlock):
    """Holding registers 0x0000-0x01FF. pymodbus's context adds 1 to every address, so the
    block starts at 1 and `address - 1` is the register number on the wire."""

    def __init__(self, log):
        super().__init__(1, [0] * 0x200)
        self.log = log
        self.t0 = time.monotonic()

    def setValues(self, address, values):
        super().setValues(address, values)
        for i, v in enumerate(values):
            register = address - 1 + i
            self.log.write(json.dumps({"t": time.monotonic() - self.t0, "register": register, "value": v}) + "\n")
            self.log.flush()
            if register == SET_VALUE:
                signed = v - 65536 if v >= 32768 else v
                super().setValues(CURRENT + 1, [round(signed / 10) & 0xFFFF])


class SlowContext(ModbusSlaveContext):
    """Every request takes `delay` seconds (a slow link or a busy device)."""

    def __init__(self, delay, **kwargs):
        super().__init__(**kwargs)
        self.delay = delay

    async def async_getValues(self, fc_as_hex, address, count=1):
        if self.delay:
            await asyncio.sleep(self.delay)
        return self.getValues(fc_as_hex, address, count)

    async def async_setValues(self, fc_as_hex, address, values):
        if self.delay:
            await asyncio.sleep(self.delay)
        self.setValues(fc_as_hex, address, values)


def pty_bridge():
    """Two pty pairs joined master to master: the server opens one slave, magdamp the other."""
    m1, s1 = os.openpty()
    m2, s2 = os.openpty()
    for fd in (s1, s2):
        tty.setraw(fd)

    def pump():
        while True:
            ready, _, _ = select.select([m1, m2], [], [])
            for src, dst in ((m1, m2), (m2, m1)):
                if src in ready:
                    try:
                        data = os.read(src, 4096)
                    except OSError:
                        return
                    os.write(dst, data)

    threading.Thread(target=pump, daemon=True).start()
    return os.ttyname(s1), os.ttyname(s2), (s1, s2)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--tcp", action="store_true")
    p.add_argument("--rtu", action="store_true")
    p.add_argument("--baud", type=int, default=115200)
    p.add_argument("--delay", type=float, default=0.0)
    p.add_argument("--log", required=True)
    args = p.parse_args()
    log = open(args.log, "w")
    block = DriverRegisters(log)
    context = ModbusServerContext(slaves=SlowContext(args.delay, hr=block), single=True)
    if args.tcp:
        import socket

        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        print(f"PORT 127.0.0.1:{port}", flush=True)
        asyncio.run(StartAsyncTcpServer(context, address=("127.0.0.1", port)))
    elif args.rtu:
        server_side, client_side, _keep = pty_bridge()
        print(f"PORT {client_side}", flush=True)
        asyncio.run(
            StartAsyncSerialServer(
                context, framer=FramerType.RTU, port=server_side, baudrate=args.baud, parity="N", stopbits=1, bytesize=8
            )
        )
    else:
        sys.exit("give --tcp or --rtu")


if __name__ == "__main__":
    main()
