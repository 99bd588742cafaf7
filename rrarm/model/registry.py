"""The one registry of kinds (docs/design.md §5 "Every kind is declared in one place").

A kind -- a controller, a plant, a reference, a certificate -- is one entry: a frozen dataclass
that declares every property the rest of rrarm reads about it (compare Gymnasium's EnvSpec).
Nothing outside the entry names a kind or keeps a list of kinds: the scenario schema, the closed
loop's structure key, rrarm-verify and the tests read the entries.

    @dataclass(frozen=True)
    class ReferenceEntry(Entry):
        what: ClassVar[str] = "reference"
        space: str = required("'joint' or 'task': who may consume it")
        ...

    REFERENCES = Registry(ReferenceEntry, builtins="rrarm.sim.reference_specs")
    REFERENCES.register(ReferenceEntry("chirp", ...))   # RegistryError naming the entry and the property

A property declared with ``required(why)`` has no default: an entry that leaves it out is refused
when it is made, in one line naming the kind, the entry and the property.  ``Entry.validate()`` (a
subclass's own rules, e.g. a value outside its choices) runs at the same time.  The registry of
each kind lives in the layer of that kind (controllers in rrarm.control, plants and references in
rrarm.sim, certificates in rrarm.stability); this module is the one implementation they share.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from importlib import import_module
from typing import ClassVar, Generic, Iterator, TypeVar


class RegistryError(ValueError):
    """An entry that cannot be registered; the message names the kind, the entry and the property."""


class _Required:
    """The default of a property an entry must state (no value stands in for it)."""

    def __repr__(self) -> str:
        return "<required>"


REQUIRED = _Required()


def required(why: str):
    """A dataclass field that an entry must give: `why` is what the error says it is for."""
    return dataclasses.field(default=REQUIRED, metadata={"required": why})


SPACES = ("joint", "task")          # a law's coordinates, a reference's consumers, a plant's environment


def boolean(entry, name: str) -> None:
    """RegistryError unless the property `name` of `entry` is True or False."""
    if not isinstance(getattr(entry, name), bool):
        raise entry.error(name, f"must be True or False, got {getattr(entry, name)!r}")


def choices(entry, name: str, allowed: tuple) -> None:
    """RegistryError unless the property `name` of `entry` is one of `allowed`."""
    value = getattr(entry, name)
    if value not in allowed:
        raise entry.error(name, f"must be one of {', '.join(map(repr, allowed))}, got {value!r}")


@dataclass(frozen=True)
class Entry:
    """Base of the entries of every kind: a name, and the check of the required properties."""

    name: str
    what: ClassVar[str] = "kind"          # the kind's word in messages: "controller", "plant", ...

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise RegistryError(f"{self.what} entry {self.name!r}: name must be a non-empty string")
        for f in dataclasses.fields(self):
            if getattr(self, f.name) is REQUIRED:
                raise self.error(f.name, f"is required ({f.metadata['required']})")
        self.validate()

    def validate(self) -> None:
        """A subclass's own rules on its properties (raise self.error(...))."""

    def error(self, prop: str, message: str) -> RegistryError:
        return RegistryError(f"{self.what} entry {self.name!r}: property {prop!r} {message}")


E = TypeVar("E", bound=Entry)


class Registry(Generic[E]):
    """The entries of one kind, in registration order (the built-in ones first: `builtins` is the
    module whose import registers them, imported on first read)."""

    def __init__(self, entry_type: type, builtins: str | None = None):
        self.entry_type, self.builtins = entry_type, builtins
        self._entries: dict[str, E] = {}
        self.version = 0                  # bumped on every change (the schema rebuilds its unions)

    def register(self, entry: E) -> E:
        """Add (or replace) an entry; RegistryError when it is not an entry of this kind."""
        if not isinstance(entry, self.entry_type):
            raise RegistryError(f"a {self.entry_type.what} registry takes {self.entry_type.__name__}, "
                                f"got {type(entry).__name__}")
        self._entries[entry.name] = entry
        self.version += 1
        return entry

    def unregister(self, name: str) -> None:
        self._entries.pop(name, None)
        self.version += 1

    def all(self) -> dict[str, E]:
        """Every entry (importing the built-in ones first)."""
        if self.builtins is not None:
            import_module(self.builtins)
        return self._entries

    def get(self, name: str) -> E | None:
        return self.all().get(name)

    def __getitem__(self, name: str) -> E:
        entries = self.all()
        if name not in entries:
            raise KeyError(f"no {self.entry_type.what} {name!r} is registered (known: {', '.join(entries)})")
        return entries[name]

    def __contains__(self, name) -> bool:
        return name in self.all()

    def __iter__(self) -> Iterator[str]:
        return iter(self.all())

    def items(self):
        return self.all().items()

    def values(self):
        return self.all().values()

    def where(self, **properties) -> list[E]:
        """The entries whose properties equal the given values."""
        return [e for e in self.values() if all(getattr(e, k) == v for k, v in properties.items())]
