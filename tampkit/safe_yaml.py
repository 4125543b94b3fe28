"""Reading YAML written by users (scene files) with a bound on what aliases may expand to.

YAML aliases (`*name`) repeat an anchored node without copying it, so a few kilobytes of nested
aliases stand for gigabytes once anything walks the data (str(), a message quoting a value, a
copy): the "billion laughs" file. The composed node graph is measured, aliases counted as the
copies they stand for, before any Python object is built, and a document that aliases would
blow up is refused as bad input.

libyaml composes a document in C, where neither a time-limit check nor the alarm can reach it: a
large file (FORK_ABOVE characters) inside a solve with a time limit is therefore read in a forked
child, which the solve stops at its deadline.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Any, Iterator

import yaml

from tampkit.core import limits
from tampkit.core.errors import InputError
from tampkit.forked import can_fork, run_forked

# Nodes that aliases may add to a document when expanded (every shipped scene adds none; one
# that repeats a 20-node body through aliases 10,000 times adds 200,000). Nodes written out in
# the file itself do not count: their number is bounded by the file's size.
MAX_ALIAS_NODES = 1_000_000
STRING_CHARS = 100      # a string scalar counts as one node per this many characters

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)     # libyaml when present: 10x faster on big scenes


FORK_ABOVE = 1_000_000      # characters: about 10,000 bodies, a second or more of parsing


def load_yaml(text: str, source: str) -> Any:
    """Parse one YAML document safely; InputError (naming the file and line) on a syntax error, on a
    recursive alias, on a key given twice in one mapping, or when aliases expand it by more than
    MAX_ALIAS_NODES nodes."""
    if len(text) > FORK_ABOVE and math.isfinite(limits.remaining()) and can_fork():
        return _load_in_child(text, source)
    return _load(text, source)


def _load_in_child(text: str, source: str) -> Any:
    """_load in a forked child, stopped at the current deadline (TimeLimitReached)."""
    try:
        return run_forked(lambda: _load(text, source), timeout=limits.remaining(), what=f"reading {source}")
    except TimeoutError:
        raise limits.TimeLimitReached("loading the scene", limits.current().limit) from None


def _load(text: str, source: str) -> Any:
    loader = _Loader(text)
    try:
        with _as_input_error(source, "YAML syntax error"):
            node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(node, source)
        with _as_input_error(source, "YAML error"):
            return loader.construct_document(node)
    finally:
        loader.dispose()


@contextmanager
def _as_input_error(source: str, what: str) -> Iterator[None]:
    """PyYAML's errors as InputErrors naming the file, line and column."""
    try:
        yield
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise InputError(f"{what}: {getattr(exc, 'problem', None) or exc}", source=source,
                         line=mark.line + 1 if mark else None,
                         column=mark.column + 1 if mark else None) from None
    except RecursionError:
        raise InputError("YAML nested too deeply to read", source=source) from None


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return node.value
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _scalar_size(node: yaml.Node) -> int:
    # a long string counts by its length: one string aliased many times is as big as many nodes
    return 1 + len(node.value) // STRING_CHARS


def _check_expansion(root: yaml.Node, source: str) -> None:
    """Refuse a node graph whose aliases (shared nodes) expand it by more than MAX_ALIAS_NODES nodes.

    Sizes are computed once per distinct node (post-order, iteratively: no recursion limit), so
    the check itself costs time linear in the file, not in the expansion.
    """
    if isinstance(root, yaml.ScalarNode):
        return
    size: dict[int, int] = {}          # expanded size of each distinct collection node
    written = 0                        # the size of the file's nodes, each counted once
    seen_scalars: set[int] = set()
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            on_path.discard(key)
            total = 1
            for c in _children(node):
                if isinstance(c, yaml.ScalarNode):
                    total += _scalar_size(c)
                    if id(c) not in seen_scalars:
                        seen_scalars.add(id(c))
                        written += _scalar_size(c)
                else:
                    total += size[id(c)]
            size[key] = total
            written += 1
            if total - written > MAX_ALIAS_NODES:
                raise InputError(
                    f"YAML aliases expand this document to at least {total:,} nodes from the {written:,} "
                    f"written (at most {MAX_ALIAS_NODES:,} more are allowed): refused before it fills the "
                    "memory (nested aliases, a 'billion laughs' file?)",
                    source=source, line=node.start_mark.line + 1, column=node.start_mark.column + 1)
            continue
        if key in size:
            continue
        if key in on_path:
            raise InputError("a YAML alias refers to a node that contains it (a recursive structure)",
                             source=source, line=node.start_mark.line + 1, column=node.start_mark.column + 1)
        on_path.add(key)
        if isinstance(node, yaml.MappingNode):
            _check_unique_keys(node, source)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node)
                     if not isinstance(c, yaml.ScalarNode) and id(c) not in size)


def _check_unique_keys(node: yaml.MappingNode, source: str) -> None:
    """Refuse a mapping that gives one key twice (PyYAML keeps the last value silently).

    A scene with `base_position` twice means one of the two is a mistake; which one the user
    meant is theirs to say. Merge keys (`<<`) may repeat: they are not values.
    """
    seen: dict[tuple[str, str], yaml.Node] = {}
    for k, _ in node.value:
        if not isinstance(k, yaml.ScalarNode) or k.tag == "tag:yaml.org,2002:merge":
            continue
        first = seen.get((k.tag, k.value))
        if first is not None:
            raise InputError(f"duplicate key {k.value[:80]!r} (first given at line {first.start_mark.line + 1}; "
                             "YAML would keep only the last value)",
                             source=source, line=k.start_mark.line + 1, column=k.start_mark.column + 1)
        seen[(k.tag, k.value)] = k
