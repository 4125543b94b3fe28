"""Checks of a PDDL domain and problem before unified-planning parses them: nesting, names, types.

unified-planning reports some faults without a place (a duplicate name, with advice about an
environment flag), some with a raw exception text, and a deep formula as "maximum recursion depth
exceeded". Reading the files as s-expressions first (iteratively: no recursion) finds these faults
with the file, line and column, in tampkit's words:

* a formula nested more than MAX_NESTING parentheses deep;
* a problem whose `(:domain NAME)` is not the domain file's name;
* an undeclared type in :constants, :objects, predicate or action parameters;
* a name declared twice: an object or constant twice, an object that is also a type, predicate
  or action (unified-planning gives them one namespace), a parameter twice in one action;
* a feature that unified-planning's reader cannot read (derived predicates, preferences), which it
  would report as a syntax error somewhere else: refused as unsupported, naming the feature.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from tampkit.core.errors import InputError, UnsupportedFeature, brief
from tampkit.pddl.support import UNREADABLE, WHAT_IS_SUPPORTED

# Parentheses deep a PDDL file may nest (define, goal and a formula nested 90 deep fit). The
# parser recurses about 40 Python frames per level; tampkit parses with room for this depth.
MAX_NESTING = 100


@dataclass
class Atom:
    """A token that is not a parenthesis, where it stands in its file."""

    text: str
    line: int
    column: int


@dataclass
class SExp:
    """A parenthesised list, where it opens in its file."""

    items: list = field(default_factory=list)
    line: int = 0
    column: int = 0

    def head(self) -> str:
        """The lower-cased first atom ("" when the list is empty or starts with a list)."""
        return self.items[0].text.lower() if self.items and isinstance(self.items[0], Atom) else ""


def read_sexps(text: str, source: str) -> tuple[list, bool]:
    """The file's top-level s-expressions (comments dropped) and whether its parentheses balance;
    InputError beyond MAX_NESTING.

    Unbalanced parentheses are left to unified-planning's parser, which reports them with a place.
    """
    top: list = []
    balanced = True
    stack: list[SExp] = []
    line, col, i, n = 1, 1, 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line, col, i = line + 1, 1, i + 1
            continue
        if c.isspace():
            col, i = col + 1, i + 1
            continue
        if c == ";":
            j = text.find("\n", i)
            j = n if j < 0 else j
            col, i = col + (j - i), j
            continue
        if c == "(":
            if len(stack) >= MAX_NESTING:
                raise InputError(f"parentheses nested more than {MAX_NESTING} deep (tampkit reads formulas up to "
                                 f"{MAX_NESTING} levels; flatten nested (and (and ...)) into one and)",
                                 source=source, line=line, column=col)
            node = SExp([], line, col)
            (stack[-1].items if stack else top).append(node)
            stack.append(node)
            col, i = col + 1, i + 1
            continue
        if c == ")":
            if stack:
                stack.pop()
            else:
                balanced = False
            col, i = col + 1, i + 1
            continue
        j = i
        while j < n and not text[j].isspace() and text[j] not in "();":
            j += 1
        (stack[-1].items if stack else top).append(Atom(text[i:j], line, col))
        col, i = col + (j - i), j
    return top, balanced and not stack


def _typed(items: list) -> list[tuple[Atom, Atom | SExp | None]]:
    """(name, its type) of a typed list `a b - t c - (either u v) d`; None: untyped (object)."""
    out: list[tuple[Atom, Atom | SExp | None]] = []
    pending: list[Atom] = []
    k = 0
    while k < len(items):
        it = items[k]
        if isinstance(it, Atom) and it.text == "-" and k + 1 < len(items):
            out.extend((name, items[k + 1]) for name in pending)
            pending = []
            k += 2
            continue
        if isinstance(it, Atom):
            pending.append(it)
        k += 1
    out.extend((name, None) for name in pending)
    return out


def _type_names(t: Atom | SExp | None) -> list[Atom]:
    if t is None:
        return []
    if isinstance(t, Atom):
        return [t]
    return [a for a in t.items[1:] if isinstance(a, Atom)] if t.head() == "either" else []


def _define(tree: list, kind: str, source: str) -> tuple[SExp | None, Atom | None]:
    """The (define (KIND NAME) ...) form and its NAME atom."""
    for node in tree:
        if isinstance(node, SExp) and node.head() == "define" and len(node.items) > 1:
            first = node.items[1]
            if isinstance(first, SExp) and first.head() == kind and len(first.items) > 1 \
                    and isinstance(first.items[1], Atom):
                return node, first.items[1]
            return node, None
    return None, None


def _sections(define: SExp) -> dict[str, list[SExp]]:
    out: dict[str, list[SExp]] = {}
    for node in define.items[2:]:
        if isinstance(node, SExp) and node.head().startswith(":"):
            out.setdefault(node.head(), []).append(node)
    return out


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError):
        return ""                       # the reader reports unreadable files


def check_declarations(domain_file: str | Path, problem_file: str | Path | None = None) -> None:
    """Raise InputError (file:line:col) for the faults listed in this module's docstring."""
    dsrc = str(domain_file)
    dtree, dok = read_sexps(_read(Path(domain_file)), dsrc)
    ptree, pok = read_sexps(_read(Path(problem_file)), str(problem_file)) if problem_file is not None else ([], True)
    if not (dok and pok):
        return                          # a syntax error comes first: unified-planning's parser names its place
    _refuse_unreadable(dtree, dsrc)
    _refuse_unreadable(ptree, str(problem_file))
    ddef, dname = _define(dtree, "domain", dsrc)
    if ddef is None:
        return                          # not a domain: unified-planning's parser says what is wrong
    secs = _sections(ddef)
    where: dict[str, tuple[str, Atom, str]] = {}     # lower-case name -> (file, atom, what it is)

    def declare(name: Atom, what: str, src: str) -> None:
        key = name.text.lower()
        if key in where:
            fsrc, first, fwhat = where[key]
            at = f"{'' if fsrc == src else Path(fsrc).name + ':'}{first.line}:{first.column}"
            raise InputError(f"{brief(name.text)} is declared twice: as {what} here and as {fwhat} at {at} "
                             "(objects, constants, types, predicates and actions need distinct names)",
                             source=src, line=name.line, column=name.column)
        where[key] = (src, name, what)

    types: set[str] = {"object"}
    typed_domain = ":types" in secs
    for sec in secs.get(":types", []):
        for name, parent in _typed(sec.items[1:]):
            declare(name, "a type", dsrc)
            types.add(name.text.lower())
            # a parent that is never listed itself is declared by its use (as unified-planning reads it)
            types.update(p.text.lower() for p in _type_names(parent))

    def check_type(t: Atom | SExp | None, src: str, what: str) -> None:
        for a in _type_names(t):
            if a.text.lower() not in types:
                known = ", ".join(sorted(types - {"object"})) or "none"
                hint = "" if typed_domain else " and the domain has no :types section"
                raise InputError(f"unknown type {brief(a.text)} for {what} (the domain's :types declare: "
                                 f"{known}{hint})", source=src, line=a.line, column=a.column)

    for sec in secs.get(":predicates", []):
        for pred in sec.items[1:]:
            if isinstance(pred, SExp) and pred.items and isinstance(pred.items[0], Atom):
                declare(pred.items[0], "a predicate", dsrc)
                _parameters(pred.items[1:], dsrc, f"predicate {pred.items[0].text}", check_type)
    for key in (":action", ":durative-action"):
        for act in secs.get(key, []):
            if len(act.items) < 2 or not isinstance(act.items[1], Atom):
                continue
            declare(act.items[1], "an action", dsrc)
            for k, it in enumerate(act.items):
                if isinstance(it, Atom) and it.text.lower() == ":parameters" and k + 1 < len(act.items) \
                        and isinstance(act.items[k + 1], SExp):
                    _parameters(act.items[k + 1].items, dsrc, f"action {act.items[1].text}", check_type)
    for sec in secs.get(":constants", []):
        for name, t in _typed(sec.items[1:]):
            check_type(t, dsrc, f"constant {name.text}")
            declare(name, "a constant", dsrc)

    if problem_file is None:
        return
    psrc = str(problem_file)
    pdef, _ = _define(ptree, "problem", psrc)
    if pdef is None:
        return
    psecs = _sections(pdef)
    for sec in psecs.get(":domain", []):
        if len(sec.items) > 1 and isinstance(sec.items[1], Atom) and dname is not None \
                and sec.items[1].text.lower() != dname.text.lower():
            a = sec.items[1]
            raise InputError(f"the problem is for domain {brief(a.text)}, but the domain file defines "
                             f"{brief(dname.text)} ({Path(dsrc).name}:{dname.line})", source=psrc,
                             line=a.line, column=a.column)
    for sec in psecs.get(":objects", []):
        for name, t in _typed(sec.items[1:]):
            check_type(t, psrc, f"object {name.text}")
            declare(name, "an object", psrc)


def _parameters(items: list, src: str, what: str, check_type) -> None:
    """Check a parameter list `?a ?b - t`: declared types, no name twice."""
    seen: dict[str, Atom] = {}
    for name, t in _typed(items):
        check_type(t, src, f"parameter {name.text} of {what}")
        key = name.text.lower()
        if key in seen:
            first = seen[key]
            raise InputError(f"parameter {brief(name.text)} of {what} is declared twice (first at "
                             f"{first.line}:{first.column})", source=src, line=name.line, column=name.column)
        seen[key] = name


def _refuse_unreadable(tree: list, src: str) -> None:
    """UnsupportedFeature (file:line:col) at the first use of a feature of support.UNREADABLE.

    A `(:derived ...)` section, `:derived-predicates` among the requirements, a `(preference ...)`
    form anywhere (goals, preconditions, constraints). Iterative: no recursion limit.
    """
    stack = list(reversed(tree))
    while stack:
        node = stack.pop()
        if isinstance(node, Atom):
            continue
        head = node.head()
        what, at = UNREADABLE.get(head), node
        if head == ":requirements":
            req = next((a for a in node.items[1:] if isinstance(a, Atom) and a.text.lower() in UNREADABLE), None)
            if req is not None:
                what, at = UNREADABLE[req.text.lower()], req
        if what is not None:
            raise UnsupportedFeature(f"unsupported PDDL feature: {what} ({WHAT_IS_SUPPORTED})",
                                     source=src, line=at.line, column=at.column)
        stack.extend(reversed(node.items))
