#!/usr/bin/python3
"""An independent Modbus client for headcal's tests: pymodbus 3.0.0 reads one value and decodes
it with its own BinaryPayloadDecoder, so our encoding is checked by code that is not ours.

  pymodbus_client.py (--tcp PORT | --rtu DEVICE [--baud B] [--parity N|E|O]) [--unit ID]
                     --table holding|input --address A --type int16|uint16|int32|uint32|float32
                     [--order ABCD|CDAB|BADC|DCBA]

Prints "VALUE <number>" and exits 0, or prints the error and exits 1.
"""
import argparse
import sys

from pymodbus.client import ModbusSerialClient, ModbusTcpClient
from pymodbus.constants import Endian
from pymodbus.payload import BinaryPayloadDecoder


def main():
    ap = argparse.ArgumentParser()
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument("--tcp", type=int)
    where.add_argument("--rtu")
    ap.add_argument("--baud", type=int, default=19200)
    ap.add_argument("--parity", default="N")
    ap.add_argument("--unit", type=int, default=1)
    ap.add_argument("--table", choices=("holding", "input"), required=True)
    ap.add_argument("--address", type=int, required=True)
    ap.add_argument("--type", required=True,
                    choices=("int16", "uint16", "int32", "uint32", "float32"))
    ap.add_argument("--order", default="ABCD", choices=("ABCD", "CDAB", "BADC", "DCBA"))
    a = ap.parse_args()

    if a.tcp is not None:
        client = ModbusTcpClient("127.0.0.1", port=a.tcp, timeout=3)
    else:
        client = ModbusSerialClient(a.rtu, baudrate=a.baud, parity=a.parity, timeout=3)
    if not client.connect():
        print("cannot connect")
        return 1
    words = 1 if a.type.endswith("16") else 2
    read = (client.read_holding_registers if a.table == "holding"
            else client.read_input_registers)
    rr = read(a.address, words, slave=a.unit)
    client.close()
    if rr.isError():
        print(f"error: {rr}")
        return 1
    # byte order within a register: A before B (ABCD, CDAB) or swapped; word order: which
    # register holds the high half
    byteorder = Endian.Big if a.order in ("ABCD", "CDAB") else Endian.Little
    wordorder = Endian.Big if a.order in ("ABCD", "BADC") else Endian.Little
    d = BinaryPayloadDecoder.fromRegisters(rr.registers, byteorder=byteorder,
                                           wordorder=wordorder)
    value = {"int16": d.decode_16bit_int, "uint16": d.decode_16bit_uint,
             "int32": d.decode_32bit_int, "uint32": d.decode_32bit_uint,
             "float32": d.decode_32bit_float}[a.type]()
    print(f"VALUE {value!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
