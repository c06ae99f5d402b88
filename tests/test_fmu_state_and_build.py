"""FMU states in a data-only format (never pickle) and reproducible FMU builds."""

from __future__ import annotations

import os
import pickle
import struct
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from ftc_fmu.backends.python.build import build_fmu
from ftc_fmu.fmu.registry import available_scripts
from ftc_fmu.backends.python.state_codec import MAGIC, StateFormatError, decode_state, encode_state

from .fmi_helpers import open_fmu


class _CreatesAFile:
    """Unpickling this runs ``open(path, 'w')``: what a malicious state file would do."""

    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self):
        return (open, (self.path, "w"))


#: The serialized header both binaries write (fmi2_python.c, ftc_instance.c): magic, format
#: version, runtime (2: Python), payload size, CRC-32 (zlib's, of header with this field 0 and
#: payload), 4 reserved bytes, GUID (64 bytes, NUL-padded); the Python FMU's payload is the FMI
#: state (uint32) and then the state codec's bytes.
HEADER = struct.Struct("<8sIIQII64s")


def _serialized(guid: str, codec_bytes: bytes, mode: int = 2) -> bytes:
    payload = struct.pack("<I", mode) + codec_bytes
    header = HEADER.pack(b"FTCSTATE", 2, 2, len(payload), 0, 0, guid.encode())
    crc = zlib.crc32(header + payload)
    return HEADER.pack(b"FTCSTATE", 2, 2, len(payload), crc, 0, guid.encode()) + payload


def test_a_pickle_payload_is_refused_by_deserialize_and_never_executed(fmu, tmp_path):
    target = tmp_path / "created_by_pickle"
    payload = pickle.dumps({"block": _CreatesAFile(str(target))})
    with open_fmu(fmu("pid_controller")) as handle:
        handle.initialize()
        with pytest.raises(FMICallException, match="fmi2DeSerializeFMUstate failed with status 3"):
            handle.fmu.deSerializeFMUstate(payload)  # bare: no header
        assert handle.log[-1] == ("fmi2DeSerializeFMUstate: not a serialized state of this FMU: it has no ftc-fmu "
                                  "state header")
        with pytest.raises(FMICallException, match="fmi2DeSerializeFMUstate failed with status 3"):
            handle.fmu.deSerializeFMUstate(_serialized(handle.description.guid, payload))  # with a valid header
    assert not target.exists()
    message = [line for line in handle.log if "fmi2DeSerializeFMUstate failed" in line]
    assert message and "pickle data is never loaded" in message[0], handle.log


@pytest.mark.parametrize("name", ["pid_controller", "actuator_fault_3"])
def test_a_native_state_carries_zlibs_crc32(native_fmu, name):
    """The native runtime's CRC-32 (slicing by 8) is zlib's, for a small state and for a state of
    megabytes (actuator_fault_3's delay lines), and any one flipped bit is refused."""
    with open_fmu(native_fmu(name)) as handle:
        handle.initialize()
        for k in range(25):
            handle.fmu.doStep(k * 1e-3, 1e-3)
        data = bytes(handle.fmu.serializeFMUstate(handle.fmu.getFMUstate()))
        magic, version, runtime, size, crc, _, guid = HEADER.unpack_from(data)
        assert (magic, runtime, size) == (b"FTCSTATE", 1, len(data) - HEADER.size)
        assert guid.rstrip(b"\0").decode() == handle.description.guid
        assert crc == zlib.crc32(data[:24] + b"\0" * 4 + data[28:])
        for position in (3, HEADER.size + 7, len(data) // 2 + 5, len(data) - 1):
            flipped = bytearray(data)
            flipped[position] ^= 0x01
            with pytest.raises(FMICallException):
                handle.fmu.deSerializeFMUstate(bytes(flipped))


def test_a_written_state_has_the_documented_header(fmu):
    """The header's fields as HEADER reads them, its CRC-32 as zlib computes it (independent of the
    binary), and one flipped bit anywhere is refused."""
    with open_fmu(fmu("pid_controller")) as handle:
        handle.initialize()
        handle.fmu.doStep(0.0, 0.01)
        data = bytes(handle.fmu.serializeFMUstate(handle.fmu.getFMUstate()))
        magic, version, runtime, size, crc, _, guid = HEADER.unpack_from(data)
        assert (magic, version, runtime, size) == (b"FTCSTATE", 2, 2, len(data) - HEADER.size)
        assert guid.rstrip(b"\0").decode() == handle.description.guid
        assert crc == zlib.crc32(data[:24] + b"\0" * 4 + data[28:])  # the crc field: bytes 24..28
        assert data[HEADER.size + 4:].startswith(MAGIC)
        for position in (0, 13, 30, HEADER.size + 1, len(data) - 1):
            flipped = bytearray(data)
            flipped[position] ^= 0x10
            with pytest.raises(FMICallException):
                handle.fmu.deSerializeFMUstate(bytes(flipped))
            assert "fmi2DeSerializeFMUstate: not a serialized state of this FMU" in handle.log[-1]


def test_the_codec_refuses_foreign_classes_and_tags(tmp_path):
    with pytest.raises(StateFormatError, match="cannot store a value of type"):
        encode_state({"f": _CreatesAFile("x")})
    header = MAGIC + b"1\n"
    for body, match in [(b'{"$object": ["os", "system", {"$dict": []}]}', "not code of this FMU"),
                        (b'{"$object": ["ftc_fmu.core.block", "Block.__init__.__globals__", {"$dict": []}]}',
                         "not a class of this FMU"),
                        (b'{"$ndarray": ["|O", [1], "AAAAAAAAAAA="]}', "not a numeric dtype"),
                        (b'{"$generator": ["RandomState", {}]}', "unknown bit generator"),
                        (b'{"$eval": "1"}', "unknown tag"), (b"not json", "invalid JSON")]:
        with pytest.raises(StateFormatError, match=match):
            decode_state(header + body)
    with pytest.raises(StateFormatError, match="format version"):
        decode_state(MAGIC + b"2\n{}")


def test_the_codec_round_trips_the_data_of_block_states():
    rng = np.random.default_rng(7)
    rng.normal(size=3)
    state = {"a": np.arange(6.0).reshape(2, 3), "n": np.int64(3), "f": np.float64(0.5), "t": (1, "x", None),
             "nan": float("nan"), "big": 2**100, 3: [True, {1.5: "k"}], "s": {1, 2}, "rng": rng}
    restored = decode_state(encode_state(state))
    assert np.array_equal(restored["a"], state["a"]) and restored["a"].dtype == state["a"].dtype
    assert restored["n"] == 3 and restored["n"].dtype == np.int64 and restored["t"] == (1, "x", None)
    assert np.isnan(restored["nan"]) and restored["big"] == 2**100 and restored[3] == [True, {1.5: "k"}]
    assert restored["s"] == {1, 2}
    assert np.array_equal(restored["rng"].normal(size=5), rng.normal(size=5))


def test_every_fmu_serializes_and_restores_its_state_bit_for_bit(built_fmus):
    h = 1e-3
    for name, path in sorted(built_fmus.items()):
        with open_fmu(path) as handle:
            handle.initialize()
            outputs = [v.name for v in handle.description.modelVariables
                       if v.causality == "output" and v.type == "Real"]
            for k in range(5):
                handle.fmu.doStep(k * h, h)
            state = handle.fmu.getFMUstate()
            data = handle.fmu.serializeFMUstate(state)
            assert bytes(data)[HEADER.size + 4:].startswith(MAGIC), name

            def run():
                trace = []
                for k in range(5, 10):
                    handle.fmu.doStep(k * h, h)
                    trace.append(handle.get(*outputs))
                return trace

            first = run()
            restored = handle.fmu.deSerializeFMUstate(data)
            handle.fmu.setFMUstate(restored)
            second = run()
            handle.fmu.freeFMUstate(restored)
            handle.fmu.freeFMUstate(state)
        assert np.array_equal(np.array(first), np.array(second), equal_nan=True), name


@pytest.mark.parametrize("name", ["mass_spring_damper", "actuator_fault_2", "halfcar_ftc_controller"])
def test_two_builds_are_byte_identical_and_validate(name, tmp_path, monkeypatch):
    paths = []
    for i in (1, 2):
        monkeypatch.setenv("FTC_FMU_BUILD_DIR", str(tmp_path / f"cache{i}"))  # the binary is compiled twice
        paths.append(build_fmu(name, tmp_path / f"build{i}"))
    first, second = (p.read_bytes() for p in paths)
    assert first == second
    with zipfile.ZipFile(paths[0]) as archive:
        names = archive.namelist()
        assert names == sorted(names)
        assert {info.date_time for info in archive.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        description = archive.read("modelDescription.xml").decode()
    assert "generationDateAndTime" not in description and "<BaseUnit" in description
    assert validate_fmu(str(paths[0])) == []
    completed = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(paths[0])], capture_output=True,
                               text=True)
    assert completed.returncode == 0, completed.stdout + completed.stderr
