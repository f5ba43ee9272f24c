"""The fenced code blocks of the README and the docs pages, each with the marker on the line above
it: `<!-- runs: NAME ... -->` (a test reads the block by NAME with `block("NAME")` and runs it),
`<!-- illustrative ... -->` (not run: set-up commands, long runs, fragments), or the README's
`<!-- ci:test -->` (the test command, which .ci/run runs). Directives (```{include}```,
```{toctree}``` and the like) are not code blocks."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GENERATED = {"cli.md"}
"""Pages written by the docs build (from the argument parser), not by hand."""

MARKER = re.compile(r"^<!--\s*(runs|illustrative|ci:test)\b:?\s*([\w-]*)")
FENCE = re.compile(r"^(`{3,}|~{3,})\s*(\S*)")


@dataclass(frozen=True)
class Block:
    path: Path
    line: int
    lang: str
    code: str
    kind: str | None
    """"runs", "illustrative", "ci:test", or None for a block with no marker."""
    name: str

    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def pages() -> list[Path]:
    """The README and every hand-written page of docs/."""
    return [ROOT / "README.md", *(p for p in sorted((ROOT / "docs").glob("*.md")) if p.name not in GENERATED)]


def blocks(path: Path) -> list[Block]:
    lines = path.read_text(encoding="utf-8").splitlines()
    out, k = [], 0
    while k < len(lines):
        m = FENCE.match(lines[k])
        if not m:
            k += 1
            continue
        fence, info = m.group(1), m.group(2)
        end = next(j for j in range(k + 1, len(lines)) if lines[j].startswith(fence[0] * len(fence))
                   and not lines[j].strip(fence[0]).strip())
        if not info.startswith("{"):
            above = next((lines[j] for j in range(k - 1, -1, -1) if lines[j].strip()), "")
            marker = MARKER.match(above.strip())
            out.append(Block(path, k + 1, info, "\n".join(lines[k + 1:end]) + "\n",
                             marker.group(1) if marker else None,
                             marker.group(2) if marker and marker.group(1) == "runs" else ""))
        k = end + 1
    return out


def all_blocks() -> list[Block]:
    return [b for p in pages() for b in blocks(p)]


def block(name: str) -> str:
    """The code of the one block marked `<!-- runs: NAME -->`."""
    [found] = [b for b in all_blocks() if b.kind == "runs" and b.name == name]
    return found.code


def commands(code: str) -> list[list[str]]:
    """The `wavewarp ...` commands of a shell block, as argument lists (after the program), with
    comments dropped and `&&` chains split."""
    import shlex

    out = []
    for line in code.splitlines():
        chain = [[]]
        for word in shlex.split(line, comments=True):
            if word == "&&":
                chain.append([])
            else:
                chain[-1].append(word)
        out += [c[1:] for c in chain if c and Path(c[0]).name == "wavewarp"]
    return out
