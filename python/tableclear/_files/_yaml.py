"""The strict YAML loaders of :mod:`tableclear._files`: the checks (:class:`_Strict`) over
PyYAML's pure-Python parser or libyaml's C parser (:data:`LOADERS`)."""

from __future__ import annotations

import re
from typing import Any, ClassVar

import yaml

from tableclear._files._limits import (
    MAX_ALIAS_NODES,
    MAX_DEPTH,
    MAX_FILE_MB_ENV,
    MAX_INT_DIGITS,
    MAX_YAML_NODES,
    BadText,
    _shown,
)


class _StrictResolver(yaml.resolver.Resolver):
    """PyYAML's resolver plus YAML 1.2 exponent floats (see :data:`EXPONENT_FLOAT`)."""


# YAML 1.2 floats: PyYAML (YAML 1.1) reads 1e9 and 1e-3 as strings; they are numbers.
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
"""Floats such as ``1e9`` that YAML 1.1 reads as strings; writers must quote such strings."""
_StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789.")
)


class _Strict(yaml.composer.Composer, yaml.constructor.SafeConstructor, _StrictResolver):
    """The checks of the strict loaders, over whichever parser gives them events: a depth
    cap, a cap on nodes and on what aliases add, no cycles, unique keys and sane integers.

    Aliases are allowed because PyYAML writes them for data that shares a list (``yaml.dump``
    of two tables with the same size list gives ``&id001`` and ``*id001``); what they expand
    to is counted, so a billion-laughs chain is refused after :data:`MAX_ALIAS_NODES` nodes
    instead of being expanded later by a validator.

    Composing stays in Python (this class) with either parser: libyaml's own composer
    recurses in C without a depth check, and the checks below must see every event.
    """

    def __init__(self, max_nodes: int = MAX_YAML_NODES) -> None:
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        _StrictResolver.__init__(self)
        self._depth = 0
        self._nodes = 0
        self._max_nodes = max_nodes
        self._alias_nodes = 0
        self._expanded = 0  # nodes so far, counting what aliases expand to
        self._deepest = 0  # the deepest level reached within the node being composed
        self._sizes: dict[int, tuple[int, int]] = {}  # id(anchored node) -> (size, height)

    def compose_node(self, parent: Any, index: Any) -> Any:
        # Per node: the depth, the node count, and the running count of nodes including what
        # aliases expand to (``_expanded``). (expanded size, height) are kept for anchored
        # nodes only, the ones an alias can name; sizes and heights come from the counters,
        # so the common node costs a few additions (reading is Python-bound per node).
        event: Any = self.peek_event()  # type: ignore[attr-defined]
        mark = event.start_mark  # its line is counted from 0
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None and id(target) not in self._sizes:
                raise BadText(
                    f"YAML alias *{event.anchor} is inside its own anchor (a cycle)",
                    mark.line + 1,
                )
            node = super().compose_node(parent, index)  # an undefined alias: ComposerError
            size, height = self._sizes[id(node)]
            self._alias_nodes += size
            self._expanded += size
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise BadText(
                    f"YAML aliases expand to more than {MAX_ALIAS_NODES:,} nodes (an alias "
                    "bomb?); write the values out",
                    mark.line + 1,
                )
            if self._depth + height > MAX_DEPTH:
                raise BadText(
                    f"nested more than {MAX_DEPTH} levels deep (through aliases)",
                    mark.line + 1,
                )
            if self._depth + height > self._deepest:
                self._deepest = self._depth + height
            return node
        self._nodes += 1
        if self._nodes > self._max_nodes:
            raise BadText(_nodes_msg(self._max_nodes), mark.line + 1)
        depth = self._depth = self._depth + 1
        if depth > MAX_DEPTH:
            raise BadText(f"nested more than {MAX_DEPTH} levels deep", mark.line + 1)
        outer_deepest = self._deepest
        self._deepest = depth
        before = self._expanded
        self._expanded += 1
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth = depth - 1
        if event.anchor is not None:
            self._sizes[id(node)] = (self._expanded - before, self._deepest - depth + 1)
        if outer_deepest > self._deepest:
            self._deepest = outer_deepest
        return node

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: dict[Any, int] = {}
        if isinstance(node, yaml.MappingNode):
            for key_node, _ in node.value:
                if (
                    not isinstance(key_node, yaml.ScalarNode)
                    or key_node.tag == "tag:yaml.org,2002:merge"
                ):
                    continue  # unhashable keys (SafeConstructor names them), merge keys
                key = self.construct_object(key_node)
                line = key_node.start_mark.line + 1
                try:
                    first = seen.get(key)
                except TypeError:
                    continue
                if first is not None:
                    raise BadText(
                        f"duplicate key {_shown(key)} (first on line {first}); give each key once",
                        line,
                    )
                seen[key] = line
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: Any) -> int:
        value = str(node.value)
        if len(value) > MAX_INT_DIGITS:  # count only then: a scalar may be megabytes long
            digits = sum(map(str.isdigit, value))
            if digits > MAX_INT_DIGITS:
                raise BadText(_int_msg(digits), node.start_mark.line + 1)
        result: int = super().construct_yaml_int(node)
        return result

    yaml_constructors: ClassVar[
        dict[Any, Any]
    ] = {  # what add_constructor would do (its stub wants a stock loader)
        **yaml.constructor.SafeConstructor.yaml_constructors,
        "tag:yaml.org,2002:int": construct_yaml_int,
    }


class _StrictLoader(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, _Strict):
    """The strict loader over PyYAML's pure-Python reader, scanner and parser (the fallback:
    about 4x slower than :class:`_CStrictLoader`, see ``benchmarks/yaml_read.py``)."""

    def __init__(self, stream: str, max_nodes: int = MAX_YAML_NODES) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        _Strict.__init__(self, max_nodes)


LOADERS: dict[str, type[_Strict]] = {"python": _StrictLoader}
"""The strict loaders by parser: ``"libyaml"`` (when PyYAML has it) and ``"python"``."""

try:
    from yaml._yaml import CParser  # what yaml.cyaml re-exports
except ImportError:  # a PyYAML built without libyaml: the pure-Python parser does it all
    pass
else:

    class _CStrictLoader(_Strict, CParser):
        """The strict loader over libyaml's C scanner and parser (PyYAML's wheels ship it).

        ``_Strict`` comes first so that its Python composer, not CParser's C one, builds
        the nodes: CParser then only turns text into events.
        """

        def __init__(self, stream: str, max_nodes: int = MAX_YAML_NODES) -> None:
            CParser.__init__(self, stream)
            _Strict.__init__(self, max_nodes)

    LOADERS["libyaml"] = _CStrictLoader


def _nodes_msg(cap: int) -> str:
    return (
        f"more than {cap:,} YAML nodes (values, lists and mappings); no tableclear file "
        f"needs that many: split it, or raise the cap with {MAX_FILE_MB_ENV}=<MB> "
        "(docs/errors.md)"
    )


def _int_msg(digits: int) -> str:
    return (
        f"an integer of {digits} digits is out of range (at most {MAX_INT_DIGITS} digits); "
        "no tableclear number is that large"
    )
