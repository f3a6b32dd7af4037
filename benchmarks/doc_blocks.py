"""Generated blocks of the docs: the text between ``<!-- <name>:begin -->`` and
``<!-- <name>:end -->``."""

from __future__ import annotations

import re
from pathlib import Path


def replace_block(text: str, name: str, block: str, where: str) -> str:
    """``text`` with the block ``name`` replaced by ``block``; exits naming ``where`` (the docs
    file) if the markers are missing."""
    pattern = re.compile(
        rf"(<!-- {re.escape(name)}:begin -->\n).*?\n?(<!-- {re.escape(name)}:end -->)", re.S
    )
    if not pattern.search(text):
        raise SystemExit(f"{where}: no <!-- {name}:begin --> ... <!-- {name}:end --> block")
    return pattern.sub(lambda m: m.group(1) + block + "\n" + m.group(2), text)


def write_block(doc: Path, name: str, block: str) -> None:
    """Replace the block ``name`` of the docs file ``doc`` by ``block`` (:func:`replace_block`)."""
    doc.write_text(replace_block(doc.read_text(), name, block, str(doc)))


def publish(doc: Path, name: str, block: str, print_only: bool) -> None:
    """Print ``block``; unless ``print_only``, also write it as block ``name`` of ``doc``."""
    print(block)
    if not print_only:
        write_block(doc, name, block)
