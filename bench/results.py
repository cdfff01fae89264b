"""bench/RESULTS.md: each benchmark script owns one section and rewrites only that one.

Input: a section name and its Markdown. Output: RESULTS.md with the section replaced (or added).
"""
from __future__ import annotations

import platform
import re
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
HEADER = "# fmugen benchmark results\n\nWritten by the scripts in bench/ (each rewrites its own section).\n"


def machine() -> str:
    """One line naming the machine the figures were measured on."""
    import os

    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu or platform.processor()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def table(header: list[str], rows: list[list[object]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


#: The order of the sections in RESULTS.md.
ORDER = ("derive", "scaling", "runtime", "derivatives", "fmu", "embedded", "corpus")


def write_section(name: str, body: str) -> Path:
    """Replace the section ``name`` of RESULTS.md by ``body`` (Markdown); sections in ``ORDER``."""
    text = RESULTS.read_text() if RESULTS.exists() else HEADER
    blocks = dict(re.findall(r"<!-- begin (\S+) -->\n(.*?)\n<!-- end \1 -->", text, re.S))
    blocks[name] = body.strip()
    names = [n for n in ORDER if n in blocks] + sorted(n for n in blocks if n not in ORDER)
    out = HEADER + "".join(f"\n<!-- begin {n} -->\n{blocks[n]}\n<!-- end {n} -->\n" for n in names)
    RESULTS.write_text(out)
    return RESULTS
