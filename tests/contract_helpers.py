"""summary.json against docs/output-contract.md: every key a run writes is defined there."""

import re
from pathlib import Path

CONTRACT = Path(__file__).parent.parent / "docs" / "output-contract.md"


def summary_paths(d: dict, prefix: str = "") -> set[str]:
    """Dotted paths of a summary's keys (a list of tables as `key[]`), each environment's arena
    and accuracy as the top level's, a table keyed by environment as its own key."""
    out = set()
    for key, value in d.items():
        path = prefix + key
        out.add(path)
        if key in ("parameters", "svf_coherence", "svf_coherence_own_synapses"):
            continue
        if isinstance(value, dict):
            out |= summary_paths(value, path + ".")
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            out |= summary_paths(value[0], path + "[].")
    return {re.sub(r"^environments\[\]\.(arena|accuracy)", r"\1", p) for p in out}


def undefined_keys(summary: dict) -> list[str]:
    """The keys of `summary` that the contract does not define: in a row of their own, or by their
    own name in their parent's row."""
    defined = set(re.findall(r"`([a-z0-9_\[\].-]+)`", CONTRACT.read_text()))

    def named(path: str) -> bool:
        parent, _, leaf = path.rpartition(".")
        return path in defined or (parent.rstrip("[]") in defined and leaf in defined)

    return [p for p in sorted(summary_paths(summary)) if not named(p)]
