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

The same counts are first taken over the parser's events alone (`prescan`), before any node
is composed: composing and constructing cost a hundred times more per value than parsing,
so a 5 MB file of 100,000 robots took seconds to reach its 10,001st robot; the events get
there in a fraction of that.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.events import (
    AliasEvent,
    CollectionEndEvent,
    CollectionStartEvent,
    NodeEvent,
    SequenceStartEvent,
)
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


def prescan(text: str, max_nodes: int, max_items: int, max_depth: int) -> None:
    """Raise `_YamlLimit` at the first event that passes a bound (the counts of
    `BoundedComposer`, over the parser's events, nothing composed). A document the parser
    rejects is left to the composer, whose message names the problem."""
    parser = _event_parser(text)
    nodes = 0
    sizes: dict[str, int] = {}  # anchor -> nodes it stands for, once complete
    open_: list[list] = []  # per open collection: [is a list, items, nodes before, anchor]
    try:
        while parser.check_event():
            event = parser.get_event()
            if isinstance(event, CollectionEndEvent):
                is_list, _, before, anchor = open_.pop()
                if anchor is not None:
                    sizes[anchor] = nodes - before
                continue
            if not isinstance(event, NodeEvent):
                continue
            line = event.start_mark.line + 1
            if open_ and open_[-1][0]:
                open_[-1][1] += 1
                if open_[-1][1] > max_items:
                    raise _YamlLimit(
                        line, f"a list holds more than {max_items:,} items, the limit (of robots in a scenario)"
                    )
            if isinstance(event, AliasEvent):
                if event.anchor not in sizes and any(frame[3] == event.anchor for frame in open_):
                    raise _YamlLimit(line, f"the alias *{event.anchor} is inside what it names")
                nodes += sizes.get(event.anchor, 1)
            else:
                nodes += 1
                if isinstance(event, CollectionStartEvent):
                    open_.append([isinstance(event, SequenceStartEvent), 0, nodes - 1, event.anchor])
                    if len(open_) > max_depth:
                        raise _YamlLimit(line, f"nested more than {max_depth} levels deep")
                elif event.anchor is not None:
                    sizes[event.anchor] = 1
            if nodes > max_nodes:
                raise _YamlLimit(
                    line,
                    f"the document holds more than {max_nodes:,} values (aliases count as what they "
                    "repeat); no scenario needs that many",
                )
    except _YamlLimit:
        raise
    except yaml.YAMLError:
        return  # the composer's message names it
    finally:
        parser.dispose()


def _event_parser(text: str):
    if _HAS_LIBYAML:
        return _Parser(text)

    class EventParser(Reader, Scanner, _Parser):  # pragma: no cover - depends on the build
        def __init__(self, stream):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            _Parser.__init__(self)

        def dispose(self):
            pass

    return EventParser(text)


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
        prescan(text, max_nodes, max_items, max_depth)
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
