"""Generated blocks of the docs: the text between ``<!-- <name>:begin -->`` and ``<!-- <name>:end -->``."""

from __future__ import annotations

import re


def replace_block(text: str, name: str, block: str, where: str) -> str:
    """``text`` with the block ``name`` replaced by ``block``; exits naming ``where`` (the docs
    file) if the markers are missing."""
    pattern = re.compile(rf"(<!-- {re.escape(name)}:begin -->\n).*?\n?(<!-- {re.escape(name)}:end -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"{where}: no <!-- {name}:begin --> ... <!-- {name}:end --> block")
    return pattern.sub(lambda m: m.group(1) + block + "\n" + m.group(2), text)
