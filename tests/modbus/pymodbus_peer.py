#!/usr/bin/python3
"""An independent Modbus server for headcal's tests: pymodbus (Debian's python3-pymodbus 3.0.0)
over TCP or RTU, with registers given on the command line and a few misbehaviours.

Prints one line "READY port=N" (tcp; N is the bound port, useful with port 0) or "READY rtu"
when it serves, then runs until killed.

  --tcp PORT | --rtu DEVICE [--baud B] [--parity N|E|O]
  --unit ID                 unit id served (others get no answer / an error from pymodbus)
  --hr ADDR:V1,V2,...       holding registers (16-bit words) from ADDR
  --ir ADDR:V1,...          input registers
  --di ADDR:B1,...          discrete inputs (0/1)
  --co ADDR:B1,...          coils (0/1)
  --delay ADDR:MS           a read whose range covers ADDR answers after MS ms
  --noise ADDR:DELTA        the register at ADDR reads +DELTA, -DELTA, +DELTA, ... around its value
Addresses are 0-based protocol addresses; an address not given reads as "illegal data address".
"""
import argparse
import asyncio
import logging
import time

from pymodbus.datastore import (ModbusServerContext, ModbusSlaveContext,
                                ModbusSparseDataBlock)
from pymodbus.server.async_io import ModbusSerialServer, ModbusTcpServer
from pymodbus.transaction import ModbusRtuFramer, ModbusSocketFramer


class Block(ModbusSparseDataBlock):
    """A sparse block with an optional slow address and a noisy register."""

    def __init__(self, values, delays, noise):
        super().__init__(values)
        self.delays = delays
        self.noise = noise
        self.flip = 1

    def getValues(self, address, count=1):
        for at, ms in self.delays.items():
            if address <= at < address + count:
                time.sleep(ms / 1000.0)  # blocks the loop, as a slow device would
        out = super().getValues(address, count)
        for at, delta in self.noise.items():
            if address <= at < address + count:
                out[at - address] = (out[at - address] + self.flip * delta) & 0xFFFF
                self.flip = -self.flip
        return out


def table(specs):
    values = {}
    for spec in specs or []:
        addr, vals = spec.split(":", 1)
        for i, v in enumerate(vals.split(",")):
            values[int(addr, 0) + i] = int(v, 0)
    return values


def pairs(specs):
    return {int(a, 0): int(b, 0) for a, b in (s.split(":", 1) for s in specs or [])}


async def main():
    ap = argparse.ArgumentParser()
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument("--tcp", type=int)
    where.add_argument("--rtu")
    ap.add_argument("--baud", type=int, default=19200)
    ap.add_argument("--parity", default="N")
    ap.add_argument("--unit", type=int, default=1)
    for name in ("hr", "ir", "di", "co", "delay", "noise"):
        ap.add_argument("--" + name, action="append")
    a = ap.parse_args()
    logging.basicConfig(level=logging.CRITICAL)

    delays, noise = pairs(a.delay), pairs(a.noise)
    # an empty sparse block cannot be built: keep one unused address far away
    def block(spec):
        return Block(table(spec) or {65000: 0}, delays, noise)

    slave = ModbusSlaveContext(di=block(a.di), co=block(a.co), hr=block(a.hr),
                               ir=block(a.ir), zero_mode=True)
    context = ModbusServerContext(slaves={a.unit: slave}, single=False)
    if a.tcp is not None:
        server = ModbusTcpServer(context, framer=ModbusSocketFramer,
                                 address=("127.0.0.1", a.tcp), allow_reuse_address=True)
        task = asyncio.create_task(server.serve_forever())
        await server.serving
        port = server.server.sockets[0].getsockname()[1]
        print(f"READY port={port}", flush=True)
        await task
    else:
        server = ModbusSerialServer(context, framer=ModbusRtuFramer, port=a.rtu,
                                    baudrate=a.baud, parity=a.parity, bytesize=8, stopbits=1)
        await server.start()
        print("READY rtu", flush=True)
        await server.serve_forever()


if __name__ == "__main__":
    asyncio.run(main())
