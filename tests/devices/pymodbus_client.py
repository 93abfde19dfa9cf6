#!/usr/bin/python3
"""An independent Modbus client (python3-pymodbus 3.0, Debian's system python) for test_independent_clients.

Usage: pymodbus_client.py HOST PORT
Writes targets, reads holding and input registers back, provokes exceptions, and prints one
JSON object with what it saw. Floats are decoded from big-endian words: struct '>HH' -> '>f'.
"""
import json
import math
import struct
import sys
import time

from pymodbus.client import ModbusTcpClient
from pymodbus.other_message import ReportSlaveIdRequest


def words(value):
    return list(struct.unpack(">HH", struct.pack(">f", value)))


def floats(registers):
    return [struct.unpack(">f", struct.pack(">HH", registers[i], registers[i + 1]))[0]
            for i in range(0, len(registers), 2)]


def exception_code(response):
    return response.exception_code if response.isError() else 0


def main():
    host, port = sys.argv[1], int(sys.argv[2])
    client = ModbusTcpClient(host, port=port, timeout=2)
    if not client.connect():
        print(json.dumps({"error": "cannot connect"}))
        return 1
    out = {}
    # Targets: light (40, 10), detector (25, 200), rotation 15; then HOME via FC06.
    out["write_targets"] = exception_code(
        client.write_registers(0, words(40.0) + words(10.0) + words(25.0) + words(200.0) + words(15.0), slave=1))
    out["write_wavelength"] = exception_code(client.write_registers(10, words(632.8), slave=1))
    out["write_rays"] = exception_code(client.write_registers(12, [0x0001, 0xE240], slave=1))  # 123456
    out["home"] = exception_code(client.write_register(16, 3, slave=1))
    holding = client.read_holding_registers(0, 17, slave=1)
    out["holding_floats"] = floats(holding.registers[0:12])
    out["rays"] = (holding.registers[12] << 16) | holding.registers[13]
    out["aperture"] = floats(holding.registers[14:16])[0]
    out["command"] = holding.registers[16]
    status = client.read_input_registers(0, 20, slave=1)
    out["status"] = status.registers[0]
    out["alarm"] = status.registers[1]
    out["actual"] = floats(status.registers[2:12])
    out["count"] = (status.registers[18] << 16) | status.registers[19]
    # Exceptions come back as objects with isError(), not as raised errors.
    out["exc_unmapped"] = exception_code(client.read_holding_registers(23, 1, slave=1))
    out["exc_split"] = exception_code(client.read_input_registers(3, 2, slave=1))
    out["exc_nan"] = exception_code(client.write_registers(0, words(math.nan), slave=1))
    out["exc_horizon"] = exception_code(client.write_registers(4, words(95.0), slave=1))
    out["exc_unknown_command"] = exception_code(client.write_register(16, 9, slave=1))
    out["exc_function"] = exception_code(client.read_coils(0, 1, slave=1))
    # The hemispherical tally block: refused before a hemispherical result exists, then a 3 x 4
    # MEASURE_HEMISPHERE (command 6) read from input registers 1000 (BRDF) and 20000 (uncertainty).
    out["exc_no_tally"] = exception_code(client.read_input_registers(1000, 2, slave=1))
    out["write_bins"] = exception_code(client.write_registers(21, [3, 4], slave=1))
    out["measure_hemisphere"] = exception_code(client.write_register(16, 6, slave=1))
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        regs = client.read_input_registers(18, 2, slave=1).registers
        if ((regs[0] << 16) | regs[1]) == 1:
            break
        time.sleep(0.01)
    kind = client.read_input_registers(36, 3, slave=1).registers
    out["result_kind"], out["tally_bins"] = kind[0], kind[1:3]
    out["tally_brdf"] = floats(client.read_input_registers(1000, 24, slave=1).registers)
    out["tally_stderr"] = floats(client.read_input_registers(20000, 24, slave=1).registers)
    out["exc_past_tally"] = exception_code(client.read_input_registers(1024, 2, slave=1))
    ident = client.execute(ReportSlaveIdRequest(unit=1))
    # The reply's data: server id byte, run indicator (0xFF = ON), then the text.
    data = ident.identifier if not ident.isError() else b"\0\0"
    out["server_id_byte"], out["run_indicator"] = data[0], data[1]
    out["server_id"] = data[2:].decode("utf-8", "replace")
    client.close()
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
