"""YAML files (scenarios, sweeps, robot descriptions) -> plain Python data, with numbers read as YAML
1.2 reads them, refusing what yaml.safe_load accepts silently or chokes on:

- a key given twice in one mapping (safe_load keeps the last: ``K_D: 100`` then ``K_D: -5``
  silently runs with -5);
- collections nested deeper than MAX_DEPTH (PyYAML's composer recurses once per
  level: a 5000-deep list is a RecursionError);
- a list or mapping of more than MAX_ENTRIES entries, and more than MAX_NODES values in all with
  aliases expanded (an alias "billion laughs" is small as YAML but every later step walks the
  expansion), and an alias inside the value it names (a recursive structure).

The checks run while the document is composed, so a huge file is refused at the first value over
a limit, before it is all parsed.  Tags are those of yaml.SafeLoader: the standard YAML types only,
so ``!!python/object`` and unknown tags stay refused (yaml.constructor.ConstructorError).

Files are read by ``read_text``: regular files only (a FIFO or a device would block or never end),
at most MAX_FILE_BYTES, UTF-8.  The limits are module constants (rrarm.sim.limits lists them with
the runtime's other limits).
"""
from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import yaml
from yaml.events import AliasEvent, MappingStartEvent, SequenceStartEvent
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

# Scenario and description files are a few kB; the largest URDF of example-robot-data (tiago_dual)
# is 211 kB.  1 MiB of YAML takes PyYAML about a second.
MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 20                  # nesting of YAML collections; a scenario nests at most 6 deep
MAX_ENTRIES = 10_000            # entries of one YAML list or mapping (a 11 x 11 Gamma has 11)
MAX_NODES = 100_000             # YAML values in a file, aliases expanded (the alias "billion laughs")

_MERGE = "tag:yaml.org,2002:merge"


class YAMLRefused(ValueError):
    """A document refused by StrictLoader: `where` is the dotted path of the value ('' for the
    top level), `reason` one line."""

    def __init__(self, where: str, reason: str):
        super().__init__(f"{where}: {reason}" if where else reason)
        self.where, self.reason = where, reason


class StrictLoader(yaml.SafeLoader):
    """yaml.SafeLoader with the checks above, and numbers read as YAML 1.2 reads them: `1e-3` is
    a float (YAML 1.1, PyYAML's default, needs a dot and makes it the string '1e-3'), and `1:30`
    is not the sexagesimal 90 (it stays a string, which the schema then refuses)."""

    def __init__(self, stream):
        super().__init__(stream)
        self._path: list[str] = []       # keys and indices from the top to the value being composed
        self._depth = 0                  # collections open around it
        self._nodes = 0                  # values composed so far, aliases counted as their expansion
        self._sizes: dict[str, int] = {}         # anchor -> expanded size of its finished value
        self._mapping_paths: dict[int, str] = {}  # id(MappingNode) -> its path, for duplicate keys

    def _refuse(self, reason: str, event) -> YAMLRefused:
        path = self._path if len(self._path) <= 8 else [*self._path[:6], "..."]   # one readable line
        return YAMLRefused(".".join(path), f"{reason} (line {event.start_mark.line + 1})")

    def compose_node(self, parent, index):
        if isinstance(parent, SequenceNode) or (isinstance(parent, MappingNode) and index is None):
            # A new entry of `parent` (an item, or a key): parent.value holds the finished ones.
            if len(parent.value) >= MAX_ENTRIES:
                raise self._refuse(f"more than {MAX_ENTRIES} entries (rrfiles.yaml12.MAX_ENTRIES)", self.peek_event())
        if isinstance(parent, SequenceNode):
            segment = str(index)
        elif isinstance(parent, MappingNode) and index is not None:
            segment = str(index.value) if isinstance(index, ScalarNode) else "?"
        else:
            segment = None                # the document, or a mapping key
        if segment is not None:
            self._path.append(segment)
        try:
            return self._compose(parent, index)
        finally:
            if segment is not None:
                self._path.pop()

    def _compose(self, parent, index):
        event = self.peek_event()
        if isinstance(event, AliasEvent):
            node = super().compose_node(parent, index)          # refuses an undefined alias
            size = self._sizes.get(event.anchor)
            if size is None:
                raise self._refuse(f"alias *{event.anchor} is used inside the value it names", event)
            self._count(size, event)
            return node
        collection = isinstance(event, (SequenceStartEvent, MappingStartEvent))
        if collection and self._depth >= MAX_DEPTH:
            raise self._refuse(f"nested deeper than {MAX_DEPTH} levels (rrfiles.yaml12.MAX_DEPTH)", event)
        before = self._nodes
        self._count(1, event)
        self._depth += collection
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= collection
        if event.anchor is not None:
            self._sizes[event.anchor] = self._nodes - before
        if isinstance(node, MappingNode):
            self._mapping_paths[id(node)] = ".".join(self._path)
        return node

    def _count(self, n: int, event) -> None:
        self._nodes += n
        if self._nodes > MAX_NODES:
            raise self._refuse(f"more than {MAX_NODES} values in the file, aliases expanded "
                               "(rrfiles.yaml12.MAX_NODES)", event)

    def construct_object(self, node, deep=False):
        # An explicit tag with a value it cannot hold (`!!float "abc"`, `!!bool maybe`,
        # `!!timestamp x`) fails inside SafeConstructor with a bare ValueError / KeyError: make it
        # a ConstructorError with its line, which load_mapping reports in one line.
        try:
            return super().construct_object(node, deep=deep)
        except (yaml.YAMLError, YAMLRefused):
            raise
        except (ValueError, KeyError, TypeError, AttributeError, OverflowError, IndexError):
            value = node.value if isinstance(node, ScalarNode) else type(node).__name__
            raise yaml.constructor.ConstructorError(
                None, None, f"the value {value!r} cannot be read as {node.tag.rsplit(':', 1)[-1]}",
                node.start_mark) from None

    def construct_mapping(self, node, deep=False):
        if isinstance(node, MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE:
                    continue              # `<<: *base` entries may be overridden, by YAML's rules
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue              # unhashable: SafeConstructor refuses it below
                if first is not key_node:
                    where = ".".join(p for p in (self._mapping_paths.get(id(node), ""), str(key)) if p)
                    a, b = first.start_mark.line + 1, key_node.start_mark.line + 1
                    lines = f"at line {a} and line {b}" if a != b else f"twice on line {a}"
                    raise YAMLRefused(where, f"duplicate key {key!r} {lines}: give each key once")
        return super().construct_mapping(node, deep=deep)


def _yaml12_numbers(loader_cls) -> None:
    """Replace the YAML 1.1 int/float resolvers of loader_cls with YAML 1.2 core-schema ones."""
    numeric = {"tag:yaml.org,2002:int", "tag:yaml.org,2002:float"}
    loader_cls.yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in resolvers if tag not in numeric]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    loader_cls.add_implicit_resolver("tag:yaml.org,2002:int", re.compile(r"^(?:[-+]?[0-9]+|0x[0-9a-fA-F]+)$"),
                                     list("-+0123456789"))
    loader_cls.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
        list("-+0123456789."))


_yaml12_numbers(StrictLoader)


def _construct_int(loader, node):
    # Decimal digits are decimal (YAML 1.2): SafeConstructor would read `017` as octal 15.
    value = loader.construct_scalar(node)
    if re.fullmatch(r"[-+]?[0-9]+", value):
        return int(value, 10)
    return yaml.SafeLoader.construct_yaml_int(loader, node)


StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def load_yaml(text: str):
    """The single document of `text` as Python data; YAMLRefused or yaml.YAMLError if refused."""
    loader = StrictLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def read_text(path, what: str = "file") -> str:
    """The text of a regular file of at most MAX_FILE_BYTES, read with that bound; YAMLRefused
    (one line, without the file name) otherwise.  ``what`` names the kind of file in the message."""
    try:
        # A FIFO or a device would block open() or read() forever: only regular files.
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise YAMLRefused("", "not a regular file")
        with open(Path(path), "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)        # never read a huge file whole
    except OSError as exc:
        raise YAMLRefused("", f"cannot read: {exc.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise YAMLRefused("", f"larger than {MAX_FILE_BYTES} bytes (rrfiles.yaml12.MAX_FILE_BYTES); "
                              f"a {what} is a few kB")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise YAMLRefused("", "not a UTF-8 text file") from None


def load_mapping(path, what: str = "scenario file") -> dict:
    """The mapping of a YAML file (read_text, then load_yaml); YAMLRefused (one line, without the
    file name) when the file is refused above, not valid YAML, or not a mapping."""
    text = read_text(path, what)
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise YAMLRefused("", f"not valid YAML{where}: {getattr(exc, 'problem', exc)}") from None
    if not isinstance(data, dict):
        noun = what.removesuffix(" file")
        raise YAMLRefused("", f"expected a mapping of {noun} fields, got {type(data).__name__}")
    return data
