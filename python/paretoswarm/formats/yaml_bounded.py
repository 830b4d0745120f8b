"""YAML with bounds checked while it is read, not after: a scenario of 100,000 robots or a
file of nested aliases (the "billion laughs") is refused at the line where it passes a
limit, before the memory and the time are spent.

`load_yaml` composes the document with PyYAML's safe loader (libyaml's parser where it is
installed, PyYAML's own otherwise) and counts, as each node is composed:

- nodes, an alias counting as the whole node it stands for (`MAX_YAML_NODES`): aliases
  cost nothing to compose but everything to validate, since each use is walked again;
- the items of each list (`MAX_YAML_ITEMS`, the robot limit: a scenario's longest list is
  its robots);
- nesting depth (`MAX_YAML_DEPTH`), instead of Python's recursion limit.

An alias to a node that contains it (a recursive structure) is refused too. Every problem
is one `FormatError` naming the file and the line.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.events import AliasEvent
from yaml.nodes import SequenceNode
from yaml.resolver import Resolver

from ..errors import FormatError
from ..limits import MAX_ROBOTS, MAX_YAML_DEPTH, MAX_YAML_NODES

#: Items of one YAML list, at most: a scenario's longest list is its robots.
MAX_YAML_ITEMS = MAX_ROBOTS

try:  # libyaml's parser, when PyYAML was built with it: the events come ten times faster
    from yaml.cyaml import CParser as _Parser

    _HAS_LIBYAML = True
except ImportError:  # pragma: no cover - depends on how PyYAML was built
    from yaml.parser import Parser as _Parser
    from yaml.reader import Reader
    from yaml.scanner import Scanner

    _HAS_LIBYAML = False


class _YamlLimit(yaml.YAMLError):
    """A limit passed while composing; carries the line."""

    def __init__(self, line: int, problem: str):
        super().__init__(problem)
        self.line = line
        self.problem = problem


class BoundedComposer(Composer):
    """PyYAML's composer, counting nodes (aliases by their whole size), list items and depth
    as it goes, and refusing (`_YamlLimit`) as soon as one passes its limit."""

    def __init__(self, max_nodes: int, max_items: int, max_depth: int) -> None:
        super().__init__()
        self.max_nodes, self.max_items, self.max_depth = max_nodes, max_items, max_depth
        self.nodes = 0
        self.depth = 0
        self.sizes: dict[int, int] = {}  # id(node) -> nodes it stands for, once complete

    def _count(self, n: int, mark) -> None:
        self.nodes += n
        if self.nodes > self.max_nodes:
            raise _YamlLimit(
                mark.line + 1,
                f"the document holds more than {self.max_nodes:,} values (aliases count as what they "
                "repeat); no scenario needs that many",
            )

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(parent, SequenceNode) and isinstance(index, int) and index >= self.max_items:
            raise _YamlLimit(
                event.start_mark.line + 1,
                f"a list holds more than {self.max_items:,} items, the limit (of robots in a scenario)",
            )
        if isinstance(event, AliasEvent):
            node = super().compose_node(parent, index)
            size = self.sizes.get(id(node))
            if size is None:
                raise _YamlLimit(event.start_mark.line + 1, f"the alias *{event.anchor} is inside what it names")
            self._count(size, event.start_mark)
            return node
        self.depth += 1
        if self.depth > self.max_depth:
            raise _YamlLimit(event.start_mark.line + 1, f"nested more than {self.max_depth} levels deep")
        before = self.nodes
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        self.depth -= 1
        self.sizes[id(node)] = self.nodes - before
        return node


if _HAS_LIBYAML:

    class BoundedLoader(_Parser, BoundedComposer, SafeConstructor, Resolver):
        """libyaml's parser under the bounded composer (its own C composer is bypassed)."""

        def __init__(self, stream, max_nodes=MAX_YAML_NODES, max_items=MAX_YAML_ITEMS, max_depth=MAX_YAML_DEPTH):
            _Parser.__init__(self, stream)
            BoundedComposer.__init__(self, max_nodes, max_items, max_depth)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)

        # CParser composes in C; these make it compose with BoundedComposer's methods.
        get_single_node = BoundedComposer.get_single_node
        check_node = BoundedComposer.check_node
        get_node = BoundedComposer.get_node

else:  # pragma: no cover - depends on how PyYAML was built

    class BoundedLoader(Reader, Scanner, _Parser, BoundedComposer, SafeConstructor, Resolver):
        def __init__(self, stream, max_nodes=MAX_YAML_NODES, max_items=MAX_YAML_ITEMS, max_depth=MAX_YAML_DEPTH):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            _Parser.__init__(self)
            BoundedComposer.__init__(self, max_nodes, max_items, max_depth)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)


def load_yaml(
    text: str,
    source: str | Path,
    max_nodes: int = MAX_YAML_NODES,
    max_items: int = MAX_YAML_ITEMS,
    max_depth: int = MAX_YAML_DEPTH,
):
    """``(data, root)``: the one YAML document of ``text`` as Python data (safe types only)
    and its composed root node (for the line of a value: ``node.start_mark.line + 1``), or
    ``(None, None)`` for an empty document. Raises `FormatError` (file ``source``, the
    line, what is wrong) for invalid YAML and as soon as a bound is passed."""
    loader = BoundedLoader(text, max_nodes, max_items, max_depth)
    try:
        root = loader.get_single_node()
        data = None if root is None else loader.construct_document(root)
    except _YamlLimit as e:
        raise FormatError(source, e.line, f"not a scenario YAML: {e.problem}") from None
    except RecursionError:
        raise FormatError(source, None, "not valid YAML: nested too deeply") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise FormatError(source, mark.line + 1 if mark else None, f"not valid YAML: {problem}") from None
    finally:
        loader.dispose()
    return data, root
