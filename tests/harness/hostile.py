"""Hostile FMU archives for the tests, made in a fraction of a second and small on disk.

The zip files are written by hand (local headers, central directory, end record), so that a
member of a gibibyte of zeros costs one megabyte of deflate data computed once: after a full
flush, deflate output for a repeated block is repeated, and the CRC-32 of the whole member is
combined from the CRC of one block (zlib's ``crc32_combine``, written out here).
"""

from __future__ import annotations

import struct
import zipfile
import zlib
from pathlib import Path

_BLOCK = 1 << 20


def _gf2_times(mat: list[int], vec: int) -> int:
    out, i = 0, 0
    while vec:
        if vec & 1:
            out ^= mat[i]
        vec >>= 1
        i += 1
    return out


def _gf2_square(mat: list[int]) -> list[int]:
    return [_gf2_times(mat, mat[n]) for n in range(32)]


def crc32_combine(crc1: int, crc2: int, len2: int) -> int:
    """The CRC-32 of ``A + B`` from ``crc32(A)``, ``crc32(B)`` and ``len(B)`` (zlib's algorithm)."""
    if len2 == 0:
        return crc1
    odd = [0xEDB88320] + [1 << n for n in range(31)]
    even = _gf2_square(odd)
    odd = _gf2_square(even)
    while True:
        even = _gf2_square(odd)
        if len2 & 1:
            crc1 = _gf2_times(even, crc1)
        len2 >>= 1
        if not len2:
            break
        odd = _gf2_square(even)
        if len2 & 1:
            crc1 = _gf2_times(odd, crc1)
        len2 >>= 1
        if not len2:
            break
    return crc1 ^ crc2


def zeros_member(blocks: int) -> tuple[bytes, int, int]:
    """``(raw deflate data, crc32, size)`` of ``blocks`` MiB of zeros."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    one = c.compress(bytes(_BLOCK)) + c.flush(zlib.Z_FULL_FLUSH)
    end = c.flush(zlib.Z_FINISH)
    crc, length = None, 0
    part, part_len, left = zlib.crc32(bytes(_BLOCK)), _BLOCK, blocks  # part: 2**k blocks
    while left:
        if left & 1:
            crc = part if crc is None else crc32_combine(crc, part, part_len)
            length += part_len
        part, part_len, left = crc32_combine(part, part, part_len), 2 * part_len, left >> 1
    return one * blocks + end, crc or 0, length


def write_zip(path, members) -> Path:
    """A zip archive of ``members``: ``(name, data)`` stored, or ``(name, (deflated, crc, size))``."""
    path = Path(path)
    central, offset = [], 0
    with open(path, "wb") as f:
        for name, data in members:
            raw = name.encode("utf-8")
            if isinstance(data, tuple):
                body, crc, size, method = *data, 8
            else:
                body, crc, size, method = data, zlib.crc32(data), len(data), 0
            flag = 0x800  # names in UTF-8
            head = (b"PK\x03\x04", 20, flag, method, 0, 0x21, crc, len(body), size, len(raw), 0)
            f.write(struct.pack("<4sHHHHHIIIHH", *head))
            f.write(raw)
            f.write(body)
            attr = (0o40755 << 16) | 0x10 if name.endswith("/") else 0o100644 << 16
            central.append(
                struct.pack(
                    "<4sHHHHHHIIIHHHHHII",
                    b"PK\x01\x02",
                    20,
                    20,
                    flag,
                    method,
                    0,
                    0x21,
                    crc,
                    len(body),
                    size,
                    len(raw),
                    0,
                    0,
                    0,
                    0,
                    attr,
                    offset,
                )
                + raw
            )
            offset += 30 + len(raw) + len(body)
        directory = b"".join(central)
        f.write(directory)
        n = len(central)
        if n > 0xFFFF:  # a zip64 end record and its locator, then the classic one saying "see zip64"
            end64 = offset + len(directory)
            f.write(struct.pack("<4sQHHIIQQQQ", b"PK\x06\x06", 44, 45, 45, 0, 0, n, n, len(directory), offset))
            f.write(struct.pack("<4sIQI", b"PK\x06\x07", 0, end64, 1))
            n = 0xFFFF
        f.write(struct.pack("<4sHHHHIIH", b"PK\x05\x06", 0, 0, n, n, len(directory), offset, 0))
    return path


def shipped_members(model: str = "VerticalQuadrotor", version: int = 2) -> list[tuple[str, bytes]]:
    """The entries of a shipped FMU, as ``(name, data)``."""
    from pyco.paths import fmu_path

    with zipfile.ZipFile(fmu_path(model, version)) as zf:
        return [(i.filename, zf.read(i)) for i in zf.infolist()]


def bomb_fmu(path, mib: int = 1024) -> Path:
    """The shipped FMU with one more member of ``mib`` MiB of zeros (about ``mib`` kB on disk)."""
    return write_zip(path, [*shipped_members(), ("resources/zeros.bin", zeros_member(mib))])


def many_entries_fmu(path, n: int = 200_000) -> Path:
    """The shipped FMU with ``n`` more empty entries."""
    return write_zip(path, [*shipped_members(), *((f"resources/{k:x}", b"") for k in range(n))])


def clash_fmu(path) -> Path:
    """The shipped FMU with ``resources/x`` both a file and a folder (``resources/x/y``)."""
    return write_zip(path, [*shipped_members(), ("resources/x", b"file"), ("resources/x/y", b"in the folder")])


#: what a hostile FMU writes into its names and descriptions: a carriage return and a newline that
#: would start a forged pyco line, the C1 CSI (U+009B), a line separator, a right-to-left override
FORGED = "\r\npyco: error: FORGED LINE\u009b31m\u2028x\u2029y\u202eevil"
#: the characters of FORGED that must never reach the terminal raw
RAW = ("\r", "\x1b", "\u009b", "\u2028", "\u2029", "\u202e")


def _xml_attr(text: str) -> str:
    return text.replace("\r", "&#13;").replace("\n", "&#10;")


def forged_fmu(path) -> Path:
    """The shipped FMU whose model name, generation tool, descriptions and one more parameter's name
    hold :data:`FORGED` (XML allows all of it, as character references for CR and LF)."""
    members = shipped_members()
    out = []
    forged = _xml_attr(FORGED)
    extra = f'<ScalarVariable name="p{forged}" valueReference="99999" causality="parameter" variability="fixed"'
    extra += f' description="{forged}"><Real start="1"/></ScalarVariable>'
    for name, data in members:
        if name == "modelDescription.xml":
            xml = data.decode("utf-8")
            xml = xml.replace('modelName="', f'modelName="{forged}', 1)
            xml = xml.replace('generationTool="', f'generationTool="{forged}', 1)
            xml = xml.replace(' description="', f' description="{forged}')
            xml = xml.replace("</ModelVariables>", extra + "</ModelVariables>", 1)
            data = xml.encode("utf-8")
        out.append((name, data))
    return write_zip(path, out)


def forged_entry_fmu(path) -> Path:
    """The shipped FMU with one more entry whose name holds ESC, a newline and a forged line."""
    return write_zip(path, [*shipped_members(), ("documentation/\x1b[2J\npyco error FORGED\u202e.txt", b"x")])
